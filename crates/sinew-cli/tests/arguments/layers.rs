//! `sinew sample`'s layered evaluation end to end: `local` transforms, `--pose` specs
//! (closed forms against plain `--clip` sampling and the library's reference sampler, IK on
//! a reachable target), `--root-motion` over many loops, and located spec errors.

use std::path::PathBuf;
use std::process::Command;

use glam::{Mat4, Quat, Vec3};
use serde_json::Value;
use sinew::Transform;
use sinew_offline::demo;
use sinew_reference::sample::sample_clip;

fn sinew(args: &[&str]) -> (bool, Value, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    let v = serde_json::from_str(&stdout).unwrap_or(Value::Null);
    (
        out.status.success(),
        v,
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-layers-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn v3(v: &Value) -> Vec3 {
    let f: Vec<f32> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect();
    Vec3::new(f[0], f[1], f[2])
}

fn local(b: &Value) -> Transform {
    let l = &b["local"];
    let r: Vec<f32> = l["rotation"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect();
    Transform {
        translation: v3(&l["translation"]),
        rotation: Quat::from_xyzw(r[0], r[1], r[2], r[3]),
        scale: v3(&l["scale"]),
    }
}

fn close(a: &Transform, b: &Transform, tol: f32) -> bool {
    a.translation.abs_diff_eq(b.translation, tol)
        && a.scale.abs_diff_eq(b.scale, tol)
        && (a.rotation.dot(b.rotation).abs() - 1.0).abs() <= tol
}

#[test]
fn locals_are_the_sampled_pose_and_compose_to_the_model_matrices() {
    let (ok, v, err) = sinew(&["sample", "--clip", "walk", "--time", "0.3"]);
    assert!(ok, "{err}");
    let m = demo::build();
    let mut want = m.skeleton.rest.clone();
    sample_clip(&m.clips[0], &m.skeleton.rest, 0.3, &mut want);
    let bones = v["frames"][0]["bones"].as_array().unwrap();
    let mut model: Vec<Mat4> = Vec::new();
    for (b, bone) in bones.iter().enumerate() {
        let l = local(bone);
        assert!(close(&l, &want[b], 1e-6), "bone {b}");
        let m4 = match bone["parent"].as_u64() {
            Some(p) => model[p as usize] * l.to_mat4(),
            None => l.to_mat4(),
        };
        let printed: Vec<f32> = bone["model"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect();
        assert!(
            m4.abs_diff_eq(Mat4::from_cols_slice(&printed), 1e-5),
            "bone {b}"
        );
        model.push(m4);
    }
}

#[test]
fn a_pose_spec_of_one_full_layer_is_the_clip_and_ik_reaches_its_target() {
    let d = dir("spec");
    let spec = d.join("one.json");
    std::fs::write(
        &spec,
        r#"{"layers": [{"clip": "wave", "time": 0.8, "weight": 1.0}]}"#,
    )
    .unwrap();
    let (ok, a, err) = sinew(&["sample", "--pose", spec.to_str().unwrap(), "--time", "0"]);
    assert!(ok, "{err}");
    let (ok, b, err) = sinew(&["sample", "--clip", "wave", "--time", "0.8"]);
    assert!(ok, "{err}");
    let (fa, fb) = (&a["frames"][0], &b["frames"][0]);
    for (x, y) in fa["bones"]
        .as_array()
        .unwrap()
        .iter()
        .zip(fb["bones"].as_array().unwrap())
    {
        assert!(close(&local(x), &local(y), 2e-6));
    }
    let pa = fa["meshes"][0]["positions"].as_array().unwrap();
    let pb = fb["meshes"][0]["positions"].as_array().unwrap();
    for (x, y) in pa.iter().zip(pb) {
        assert!(v3(x).abs_diff_eq(v3(y), 1e-5));
    }
    // Two layers with an upper-body mask and IK: the foot lands on the target.
    let ik = d.join("ik.json");
    std::fs::write(
        &ik,
        r#"{"layers": [{"clip": "walk", "time": 0.3, "weight": 1.0,
                        "mask": {"default": 1.0, "bones": {"spine": 0.0}}},
                       {"clip": "wave", "time": 0.9, "weight": 1.0,
                        "mask": {"default": 0.0, "bones": {"spine": 1.0}}}],
            "additive": [{"clip": "wave", "time": 1.2, "weight": 0.5, "reference": "rest"}],
            "ik": [{"type": "two_bone", "start": "thigh_l", "mid": "shin_l", "end": "foot_l",
                    "target": [0.12, 0.25, 0.15], "pole": [0, 0, 1]}]}"#,
    )
    .unwrap();
    let (ok, v, err) = sinew(&["sample", "--pose", ik.to_str().unwrap(), "--time", "0"]);
    assert!(ok, "{err}");
    let f = &v["frames"][0];
    assert_eq!(f["ik_reached"], serde_json::json!([true]));
    let foot = f["bones"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["name"] == "foot_l")
        .unwrap();
    let m: Vec<f32> = foot["model"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect();
    assert!(Vec3::new(m[12], m[13], m[14]).abs_diff_eq(Vec3::new(0.12, 0.25, 0.15), 1e-5));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn root_motion_accumulates_whole_loops() {
    // The demo whose walk moves the hips 0.8 forward (+Z) per 1 s loop.
    let mut m = demo::build();
    let track = &mut m.clips[0].tracks[0].translation;
    let times = track.times.clone();
    for (v, t) in track.values.iter_mut().zip(&times) {
        *v += Vec3::Z * 0.8 * t;
    }
    let d = dir("root");
    let path = d.join("walker.m3d");
    sinew_formats::write_m3d_file(&m, &path).unwrap();
    let (ok, v, err) = sinew(&[
        "sample",
        path.to_str().unwrap(),
        "--clip",
        "walk",
        "--root-motion",
        "--time",
        "0.25",
        "--time",
        "7.5",
    ]);
    assert!(ok, "{err}");
    // M3D has no bone names: the hips (bone 0, the shallowest moving bone) read as "bone0".
    assert_eq!(v["root_bone"], "bone0");
    let start_hips = m.clips[0].tracks[0].translation.values[0];
    for (f, played) in v["frames"].as_array().unwrap().iter().zip([0.25f32, 7.5]) {
        let clip_time = f["clip_time"].as_f64().unwrap() as f32;
        assert!(
            (clip_time - played.rem_euclid(1.0)).abs() < 1e-4,
            "{clip_time}"
        );
        let got = v3(&f["root_motion"]["translation"]);
        let want = Vec3::Z * 0.8 * played;
        assert!(got.abs_diff_eq(want, 1e-3), "{played} s: {got} vs {want}");
        let hips = local(&f["bones"][0]).translation;
        assert!((hips.z - start_hips.z).abs() < 1e-5 && (hips.x - start_hips.x).abs() < 1e-5);
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn spec_errors_name_the_file_and_the_place() {
    let d = dir("errors");
    for (text, want) in [
        (
            r#"{"layers": [{"clip": "sprint"}]}"#,
            "layers[0].clip: no clip 'sprint'",
        ),
        (r#"{"layers": [{"clip": "walk", "wieght": 1}]}"#, ":1:"),
        (
            r#"{"additive": [{"clip": 0, "reference": "end"}]}"#,
            "additive[0].reference",
        ),
        (
            r#"{"ik": [{"type": "aim", "joint": "nose", "forward": [0,0,1], "up": [0,1,0], "pole": [0,1,0], "target": [0,0,0]}]}"#,
            "ik[0].joint: no bone named 'nose'",
        ),
        (
            r#"{"layers": [{"clip": 0, "mask": {"bones": {"tail": 1}}}]}"#,
            "layers[0].mask",
        ),
        (r#"{"threshold": 0}"#, "threshold"),
        (
            r#"{"layers": [{"clip": 0, "weight": 3e38}, {"clip": 1, "weight": 3e38}]}"#,
            "layers: the weights (times their masks) sum to",
        ),
        (
            r#"{"layers": [{"clip": 0, "mask": {"default": 3e38}}]}"#,
            "layers: the weights (times their masks) sum to",
        ),
        (
            r#"{"layers": [{"clip": 0, "weight": -1}]}"#,
            "layers[0].weight: -1: a normal layer's weight is >= 0",
        ),
        (
            r#"{"ik": [{"type": "two_bone", "start": "thigh_l", "mid": "shin_l", "end": "foot_l", "target": [0,0,0], "pole": [0,0,1], "weight": 1.5}]}"#,
            "ik[0]",
        ),
    ] {
        let p = d.join("spec.json");
        std::fs::write(&p, text).unwrap();
        let (ok, _, err) = sinew(&["sample", "--pose", p.to_str().unwrap(), "--time", "0"]);
        assert!(
            !ok && err.contains("spec.json") && err.contains(want),
            "{text}: {err}"
        );
        assert!(!err.contains("panicked"));
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_spec_of_too_many_layers_is_refused() {
    let d = dir("many");
    let layer = r#"{"clip": 0, "weight": 0.1}"#;
    let text = format!(r#"{{"layers": [{}]}}"#, vec![layer; 65].join(","));
    let p = d.join("many.json");
    std::fs::write(&p, text).unwrap();
    let (ok, _, err) = sinew(&["sample", "--pose", p.to_str().unwrap(), "--time", "0"]);
    assert!(!ok && err.contains("at most 64 layers"), "{err}");
    std::fs::remove_dir_all(&d).ok();
}
