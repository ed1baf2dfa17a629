//! The command line's deformation options: `--skinning lbs|dq` on `sample` (checked against
//! the library), `morph_weights` in `sample --json` (against the file's own keys, read with
//! the gltf crate), `render --crowd N` and `bench --gpu` (where an adapter exists).

use sinew_reference::harness;

use crate::run;
use run::sinew;

use harness::{Outcome, Skip};
use serde_json::Value;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "sample_takes_the_skinning_method",
        sample_takes_the_skinning_method,
    ),
    (
        "sample_reports_morph_weights_clamped_to_the_last_key",
        sample_reports_morph_weights_clamped_to_the_last_key,
    ),
    ("render_crowd_draws_instances", render_crowd_draws_instances),
    (
        "bench_gpu_reports_its_figures",
        bench_gpu_reports_its_figures,
    ),
];

fn positions(v: &Value) -> Vec<[f32; 3]> {
    v["frames"][0]["meshes"][0]["positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let a = p.as_array().unwrap();
            [0, 1, 2].map(|k| a[k].as_f64().unwrap() as f32)
        })
        .collect()
}

fn sample_takes_the_skinning_method() -> Outcome {
    let run = |method: &str| {
        let (ok, out, err) = sinew(&[
            "sample",
            "--clip",
            "walk",
            "--time",
            "0.4",
            "--skinning",
            method,
        ]);
        assert!(ok, "{err}");
        serde_json::from_str::<Value>(&out).unwrap()
    };
    let (lbs, dq) = (run("lbs"), run("dq"));
    // The same pose: identical bone and skinning matrices.
    assert_eq!(lbs["frames"][0]["skins"], dq["frames"][0]["skins"]);
    // The library's dual-quaternion skinning of the same frame.
    let model = sinew_offline::demo::build();
    let rig = sinew::Rig::build(&model).unwrap();
    let mut frame = sinew::Character::new(&rig);
    frame.skinning = sinew::Skinning::DualQuaternion;
    frame
        .evaluate(&rig, model.find_clip("walk"), 0.4, true)
        .unwrap();
    let (a, b) = (positions(&lbs), positions(&dq));
    let mut differ = 0;
    for (v, (p, q)) in a.iter().zip(&b).enumerate() {
        let lib = frame.skinned[0].positions[v];
        for k in 0..3 {
            assert!((q[k] - lib[k]).abs() < 1e-5, "vertex {v}: {q:?} vs {lib}");
        }
        if (0..3).any(|k| (p[k] - q[k]).abs() > 1e-4) {
            differ += 1;
        }
    }
    assert!(differ > 100, "DQ and LBS differ at {differ} vertices only");
    let (ok, _, err) = sinew(&["sample", "--time", "0", "--skinning", "quaternions"]);
    assert!(
        !ok && err.contains("'lbs'") && err.contains("'dq'"),
        "{err}"
    );
    Ok(())
}

fn sample_reports_morph_weights_clamped_to_the_last_key() -> Outcome {
    let p = harness::shared_file("gltf/AnimatedMorphCube/AnimatedMorphCube.glb")?;
    let (doc, buffers, _) = gltf::import(&p).unwrap();
    let anim = doc.animations().next().unwrap();
    let ch = anim.channels().next().unwrap();
    let reader = ch.reader(|b| Some(&buffers[b.index()]));
    let Some(gltf::animation::util::ReadOutputs::MorphTargetWeights(w)) = reader.read_outputs()
    else {
        panic!("the cube's channel animates weights");
    };
    let all: Vec<f32> = w.into_f32().collect();
    let last = &all[all.len() - 2..];
    let (ok, out, err) = sinew(&["sample", p.to_str().unwrap(), "--clip", "0", "--time", "99"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let got: Vec<f32> = v["frames"][0]["meshes"][0]["morph_weights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect();
    assert_eq!(got, last);
    Ok(())
}

/// Runs a GPU command; a machine without an adapter is a skip.
fn gpu(args: &[&str]) -> Result<(String, String), Skip> {
    let (ok, out, err) = sinew(args);
    if !ok && err.contains("no GPU adapter") {
        return Err(Skip(err));
    }
    assert!(ok, "{args:?}: {err}");
    Ok((out, err))
}

fn render_crowd_draws_instances() -> Outcome {
    let d = std::env::temp_dir().join(format!("sinew-crowd-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let (crowd, one) = (d.join("crowd.png"), d.join("one.png"));
    let (_, err) = gpu(&[
        "render",
        "--crowd",
        "9",
        "--size",
        "240x160",
        "--out",
        crowd.to_str().unwrap(),
    ])?;
    assert!(err.contains("9 instances"), "{err}");
    gpu(&[
        "render",
        "--crowd",
        "1",
        "--size",
        "240x160",
        "--out",
        one.to_str().unwrap(),
    ])?;
    let a = image::open(&crowd).unwrap().to_rgba8();
    let b = image::open(&one).unwrap().to_rgba8();
    assert_eq!(a.dimensions(), (240, 160));
    assert_ne!(a, b);
    // Nine figures: the skin-coloured heads (the demo's) appear in many places.
    let skin = |img: &image::RgbaImage| {
        img.pixels()
            .filter(|p| p.0[0] > 180 && p.0[1] > 120 && p.0[1] < 200 && p.0[2] < 170)
            .count()
    };
    assert!(skin(&a) > 0 && skin(&b) > 0);
    for bad in [
        &["render", "--crowd", "0", "--out", "x.png"][..],
        &["render", "--crowd", "20000", "--out", "x.png"],
    ] {
        let (ok, _, err) = sinew(bad);
        assert!(!ok && err.contains("--crowd"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}

fn bench_gpu_reports_its_figures() -> Outcome {
    let (out, _) = gpu(&["bench", "--gpu", "--instances", "3", "--json"])?;
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["instances"], 3);
    for k in [
        "gpu_compute_ms",
        "gpu_upload_compute_ms",
        "gpu_copy_same_bytes_ms",
        "gpu_draw_ms",
    ] {
        let x = v[k].as_f64().unwrap_or(-1.0);
        assert!(x > 0.0 && x.is_finite(), "{k} = {x}");
    }
    assert!(v["gpu_bytes_moved"].as_u64().unwrap() > 0);
    Ok(())
}
