//! `sinew retarget` and `.bvh` end to end: the demo onto itself gives its own motion back
//! (through a GLB), a map file, errors that name what could not be mapped, and a BVH
//! written by `convert` retargeted back onto the demo.

#[path = "../../test_support/harness.rs"]
mod harness;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness::Outcome;

fn main() {
    harness::run(&[
        (
            "the_demo_onto_itself_is_its_own_motion",
            the_demo_onto_itself_is_its_own_motion,
        ),
        ("maps_and_their_errors", maps_and_their_errors),
    ])
}

fn sinew(dir: &Path, args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (out.status.success(), String::from_utf8(out.stderr).unwrap())
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-retarget-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Model-space bone positions of clip 0 at `t`.
fn joints(m: &sinew::Model, t: f32) -> Vec<glam::Vec3> {
    let rig = sinew::Rig::new(m);
    let mut f = sinew::Frame::posing_only(m);
    f.pose(m, &rig, Some(0), t).unwrap();
    f.model.iter().map(|x| x.w_axis.truncate()).collect()
}

fn the_demo_onto_itself_is_its_own_motion() -> Outcome {
    let d = temp("self");
    let (ok, err) = sinew(
        &d,
        &["retarget", "demo", "demo", "out.glb", "--clip", "walk"],
    );
    assert!(ok, "{err}");
    assert!(
        err.contains("bone map (target <- source)") && err.contains("thigh_l <- thigh_l"),
        "{err}"
    );
    let out = sinew_formats::read_gltf_file(&d.join("out.glb")).unwrap();
    let demo = sinew::demo::build();
    let walk = demo.find_clip("walk").unwrap();
    let mut demo_walk = demo.clone();
    demo_walk.clips = vec![demo.clips[walk].clone()];
    let (t0, t1) = demo.clips[walk].time_range();
    for k in 0..=6 {
        let t = t0 + (t1 - t0) * k as f32 / 6.0;
        for (a, b) in joints(&demo_walk, t).iter().zip(joints(&out, t)) {
            assert!((*a - b).length() < 1e-5, "t={t}: {a} vs {b}");
        }
    }
    // Through BVH: the demo's walk written by convert, retargeted back onto the demo.
    let (ok, err) = sinew(&d, &["convert", "demo", "walk.bvh"]);
    assert!(ok, "{err}");
    let (ok, err) = sinew(&d, &["retarget", "walk.bvh", "demo", "back.glb"]);
    assert!(ok, "{err}");
    let back = sinew_formats::read_gltf_file(&d.join("back.glb")).unwrap();
    let first = demo.clips[0].clone();
    let mut demo0 = demo.clone();
    demo0.clips = vec![first];
    let (t0, t1) = demo0.clips[0].time_range();
    for k in 0..=6 {
        let t = t0 + (t1 - t0) * k as f32 / 6.0;
        for (i, (a, b)) in joints(&demo0, t)
            .iter()
            .zip(joints(&back, t - t0))
            .enumerate()
        {
            assert!(
                (*a - b).length() < 1e-4,
                "via BVH t={t} bone {i}: {a} vs {b}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}

fn maps_and_their_errors() -> Outcome {
    let d = temp("maps");
    std::fs::write(
        d.join("map.json"),
        r#"{"hips": "hips", "spine": "spine", "thigh_l": "thigh_r"}"#,
    )
    .unwrap();
    let (ok, err) = sinew(
        &d,
        &["retarget", "demo", "demo", "out.glb", "--map", "map.json"],
    );
    assert!(ok, "{err}");
    assert!(err.contains("thigh_l <- thigh_r"), "{err}");
    std::fs::write(d.join("bad.json"), r#"{"hips": "pelvis_nowhere"}"#).unwrap();
    let (ok, err) = sinew(
        &d,
        &["retarget", "demo", "demo", "out2.glb", "--map", "bad.json"],
    );
    assert!(
        !ok && err.contains("'pelvis_nowhere'") && err.contains("source"),
        "{err}"
    );
    // A skeleton without humanoid names: the error says what each side has.
    std::fs::write(
        d.join("odd.bvh"),
        "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n0 10 0\n",
    )
    .unwrap();
    let (ok, err) = sinew(&d, &["retarget", "odd.bvh", "demo", "out3.glb"]);
    assert!(
        !ok && err.contains("could not map") && err.contains("--map"),
        "{err}"
    );
    let (ok, err) = sinew(
        &d,
        &["retarget", "demo", "demo", "out4.glb", "--clip", "dance"],
    );
    assert!(
        !ok && err.contains("no clip 'dance'") && err.contains("walk"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}
