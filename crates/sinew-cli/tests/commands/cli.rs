//! The `sinew` binary end to end: info, sample's JSON contract, convert.

use crate::run;
use run::sinew;
use std::path::PathBuf;

use serde_json::Value;

use sinew_reference::harness;

use harness::Outcome;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    ("info_lists_the_demo", info_lists_the_demo),
    (
        "sample_json_follows_the_contract",
        sample_json_follows_the_contract,
    ),
    (
        "sample_without_clip_is_the_rest_pose",
        sample_without_clip_is_the_rest_pose,
    ),
    (
        "sample_soldier_matches_the_book",
        sample_soldier_matches_the_book,
    ),
    (
        "convert_writes_m3d_that_reads_back",
        convert_writes_m3d_that_reads_back,
    ),
    (
        "errors_are_reported_not_panicked",
        errors_are_reported_not_panicked,
    ),
    (
        "gltf_sample_carries_nodes_and_primitives",
        gltf_sample_carries_nodes_and_primitives,
    ),
    ("fbx_info_and_sample_by_frame", fbx_info_and_sample_by_frame),
    ("convert_between_m3d_and_glb", convert_between_m3d_and_glb),
];

fn floats(v: &Value) -> Vec<f32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect()
}

fn info_lists_the_demo() -> Outcome {
    let (ok, out, _) = sinew(&["info", "--json"]);
    assert!(ok);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["model"], "demo");
    assert!(v["bones"].as_array().unwrap().len() >= 20);
    let clips: Vec<&str> = v["clips"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        clips,
        [
            "walk", "wave", "idle", "run", "strafe_l", "strafe_r", "jump"
        ]
    );
    let (ok, text, _) = sinew(&["info"]);
    assert!(ok && text.contains("bone tree") && text.contains("upperarm_l"));
    Ok(())
}

fn sample_json_follows_the_contract() -> Outcome {
    let (ok, out, err) = sinew(&[
        "sample", "--clip", "walk", "--time", "0.25", "--time", "-1", "--json",
    ]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["model"], "demo");
    assert_eq!(v["clip"], "walk");
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 2);
    assert_eq!(frames[0]["time"], 0.25);
    assert_eq!(frames[1]["time"], -1.0);
    let f = &frames[0];
    let bones = f["bones"].as_array().unwrap();
    assert_eq!(bones[0]["parent"], Value::Null);
    assert_eq!(bones[1]["parent"], 0);
    assert_eq!(bones[0]["model"].as_array().unwrap().len(), 16);
    // skinning matrix = model matrix * inverse bind; the demo's inverse binds are pure
    // translations by -joint, so the skinning matrix's rotation part equals the bone's.
    let m = floats(&bones[6]["model"]);
    let s = floats(&f["skins"][0]["matrices"][6]);
    for i in 0..12 {
        assert!((m[i] - s[i]).abs() < 1e-6);
    }
    let mesh = &f["meshes"][0];
    assert_eq!(mesh["skin"], 0);
    let n = mesh["positions"].as_array().unwrap().len();
    assert!(n >= 5000);
    assert_eq!(mesh["normals"].as_array().unwrap().len(), n);
    assert_eq!(mesh["tangents"][0].as_array().unwrap().len(), 4);
    let nrm = floats(&mesh["normals"][100]);
    assert!(
        ((nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]).sqrt() - 1.0).abs() < 1e-5,
        "normals are normalised"
    );
    // Time -1 is before the first key: the pose at 0.
    let (_, out0, _) = sinew(&["sample", "--clip", "0", "--time", "0"]);
    let v0: Value = serde_json::from_str(&out0).unwrap();
    assert_eq!(v0["frames"][0]["bones"], frames[1]["bones"]);
    Ok(())
}

fn sample_without_clip_is_the_rest_pose() -> Outcome {
    let (ok, out, _) = sinew(&["sample", "--time", "0"]);
    assert!(ok);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["clip"], Value::Null);
    for m in v["frames"][0]["skins"][0]["matrices"].as_array().unwrap() {
        let m = floats(m);
        for (i, x) in m.iter().enumerate() {
            let id = if i.is_multiple_of(5) { 1.0 } else { 0.0 };
            assert!((x - id).abs() < 1e-5, "{m:?}");
        }
    }
    Ok(())
}

fn sample_soldier_matches_the_book() -> Outcome {
    let model = harness::shared_file("soldier/soldier.m3d")?;
    let reference = harness::shared_file("soldier/reference_t0.5.json")?;
    let (ok, out, err) = sinew(&[
        "sample",
        model.to_str().unwrap(),
        "--clip",
        "Take1",
        "--time",
        "0.5",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let r: Value = serde_json::from_slice(&std::fs::read(reference).unwrap()).unwrap();
    for (k, m) in v["frames"][0]["skins"][0]["matrices"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        // Ours: the book's un-transposed final matrix, row-major. The reference: transposed.
        let ours = floats(m);
        let book = floats(&r["final_transforms"][k]);
        for row in 0..4 {
            for col in 0..4 {
                let tol = if row == 3 { 1e-3 } else { 1e-5 };
                assert!((ours[row * 4 + col] - book[col * 4 + row]).abs() <= tol);
            }
        }
    }
    Ok(())
}

fn convert_writes_m3d_that_reads_back() -> Outcome {
    let dir = std::env::temp_dir().join(format!("sinew-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("demo.m3d");
    let (ok, _, err) = sinew(&["convert", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    let again = dir.join("again.m3d");
    let (ok, _, err) = sinew(&["convert", out.to_str().unwrap(), again.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    let (_, a, _) = sinew(&["sample", "--clip", "wave", "--time", "0.7"]);
    let (_, b, _) = sinew(&[
        "sample",
        again.to_str().unwrap(),
        "--clip",
        "wave",
        "--time",
        "0.7",
    ]);
    let (a, b): (Value, Value) = (
        serde_json::from_str(&a).unwrap(),
        serde_json::from_str(&b).unwrap(),
    );
    assert_eq!(
        a["frames"][0]["meshes"][0]["positions"],
        b["frames"][0]["meshes"][0]["positions"]
    );
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

fn errors_are_reported_not_panicked() -> Outcome {
    let bad = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sinew-formats/tests/malformed/parent_cycle.m3d");
    let (ok, _, err) = sinew(&["info", bad.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("parent_cycle.m3d:") && err.contains("does not come before it"),
        "{err}"
    );
    let (ok, _, err) = sinew(&["sample", "--clip", "sprint", "--time", "1"]);
    assert!(!ok && err.contains("no clip 'sprint'"), "{err}");
    let (ok, _, err) = sinew(&["info", "model.obj"]);
    assert!(!ok && err.contains("unknown model format"), "{err}");
    Ok(())
}

/// An FBX through `info --json` (its clip's frame rate, 24 as the data's README says) and
/// `sample --frame 9`, which is `--time 9/24`.
fn fbx_info_and_sample_by_frame() -> Outcome {
    let p = harness::shared_file("fbx/maya_kenney_character_7700_binary.fbx")?;
    let p = p.to_str().unwrap();
    let (ok, out, err) = sinew(&["info", p, "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["clips"][0]["frame_rate"].as_f64(), Some(24.0), "{out}");
    assert_eq!(v["bones"].as_array().unwrap().len(), 61);
    let by_frame = sinew(&["sample", p, "--clip", "0", "--frame", "9", "--json"]);
    let by_time = sinew(&["sample", p, "--clip", "0", "--time", "0.375", "--json"]);
    assert!(by_frame.0 && by_time.0, "{} {}", by_frame.2, by_time.2);
    let (a, b): (Value, Value) = (
        serde_json::from_str(&by_frame.1).unwrap(),
        serde_json::from_str(&by_time.1).unwrap(),
    );
    assert_eq!(a["frames"][0]["bones"], b["frames"][0]["bones"]);
    assert_eq!(a["frames"][0]["time"].as_f64(), Some(0.375));
    // A clip that keeps no frame rate is refused with the reason.
    let (ok, _, err) = sinew(&["sample", "--clip", "0", "--frame", "3"]);
    assert!(!ok && err.contains("no frame rate"), "{err}");
    Ok(())
}

fn gltf_sample_carries_nodes_and_primitives() -> Outcome {
    let p = harness::shared_file("gltf/CesiumMan/CesiumMan.glb")?;
    let (ok, out, err) = sinew(&[
        "sample",
        p.to_str().unwrap(),
        "--clip",
        "0",
        "--time",
        "0.5",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let f = &v["frames"][0];
    let bones = f["bones"].as_array().unwrap();
    assert_eq!(bones.len(), 22);
    let mut nodes: Vec<u64> = bones.iter().map(|b| b["node"].as_u64().unwrap()).collect();
    nodes.sort();
    assert_eq!(nodes, (0..22).collect::<Vec<u64>>(), "every node once");
    let mesh = &f["meshes"][0];
    assert_eq!(
        (
            mesh["node"].as_u64(),
            mesh["mesh"].as_u64(),
            mesh["primitive"].as_u64()
        ),
        (Some(2), Some(0), Some(0))
    );
    assert_eq!(mesh["positions"].as_array().unwrap().len(), 3273);
    // Node animation without a skin samples too.
    let it = harness::shared_file("gltf/InterpolationTest/InterpolationTest.glb")?;
    let (ok, out, err) = sinew(&[
        "sample",
        it.to_str().unwrap(),
        "--clip",
        "Step Translation",
        "--time",
        "0.3",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["clip"], "Step Translation");
    assert!(v["frames"][0]["skins"].as_array().unwrap().is_empty());
    Ok(())
}

fn convert_between_m3d_and_glb() -> Outcome {
    let dir = std::env::temp_dir().join(format!("sinew-cli-glb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let glb = dir.join("demo.glb");
    let (ok, _, err) = sinew(&["convert", glb.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(err.contains("winding flipped"), "{err}");
    let m3d = dir.join("back.m3d");
    let (ok, _, err) = sinew(&["convert", glb.to_str().unwrap(), m3d.to_str().unwrap()]);
    assert!(ok, "{err}");
    let (_, a, _) = sinew(&["sample", "--clip", "walk", "--time", "0.3"]);
    let (_, b, _) = sinew(&[
        "sample",
        m3d.to_str().unwrap(),
        "--clip",
        "walk",
        "--time",
        "0.3",
    ]);
    let (a, b): (Value, Value) = (
        serde_json::from_str(&a).unwrap(),
        serde_json::from_str(&b).unwrap(),
    );
    let (pa, pb) = (
        &a["frames"][0]["meshes"][0]["positions"],
        &b["frames"][0]["meshes"][0]["positions"],
    );
    for (x, y) in pa.as_array().unwrap().iter().zip(pb.as_array().unwrap()) {
        for k in 0..3 {
            assert!((x[k].as_f64().unwrap() - y[k].as_f64().unwrap()).abs() < 1e-5);
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
