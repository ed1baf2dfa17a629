//! `sinew bench` counts every mesh: BrainStem's 59 skinned meshes (their vertices counted
//! here with the gltf crate, over the meshes its nodes place), and prints no NaN where the
//! book's port does not apply.

use sinew_reference::harness;

use crate::run;
use run::sinew;

use harness::Outcome;
use serde_json::Value;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[(
    "bench_counts_every_mesh_and_prints_no_nan",
    bench_counts_every_mesh_and_prints_no_nan,
)];

fn bench_counts_every_mesh_and_prints_no_nan() -> Outcome {
    // The demo: one mesh, M3D-shaped, so the book's port is measured.
    let (ok, out, err) = sinew(&["bench", "--instances", "4", "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["vertices"], sinew_offline::demo::build().vertex_count());
    assert!(v["pose_speedup_over_book"].as_f64().is_some());
    let p = harness::shared_file("gltf/BrainStem/BrainStem.glb")?;
    let (doc, _, _) = gltf::import(&p).unwrap();
    let placed: usize = doc
        .nodes()
        .filter_map(|n| n.mesh())
        .flat_map(|m| m.primitives().collect::<Vec<_>>())
        .map(|pr| pr.get(&gltf::Semantic::Positions).map_or(0, |a| a.count()))
        .sum();
    assert_eq!(placed, 34_159);
    let path = p.to_str().unwrap();
    let (ok, out, err) = sinew(&["bench", path, "--instances", "4", "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let (skinned, rigid) = (
        v["vertices"].as_u64().unwrap(),
        v["rigid_vertices"].as_u64().unwrap(),
    );
    assert_eq!(skinned + rigid, placed as u64, "{out}");
    assert_eq!(v["skinned_meshes"], 59);
    assert!(v["book_pose_ns"].is_null());
    let (ok, text, err) = sinew(&["bench", path, "--instances", "4"]);
    assert!(ok, "{err}");
    assert!(!text.contains("NaN"), "{text}");
    assert!(
        text.contains("vertices 34159 skinned in 59 meshes"),
        "{text}"
    );
    Ok(())
}
