//! `sinew retarget` and `.bvh` end to end: the demo onto itself gives its own motion back
//! (through a GLB), a map file, errors that name what could not be mapped, and a BVH
//! written by `convert` retargeted back onto the demo.

use sinew_reference::harness;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness::Outcome;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "the_demo_onto_itself_is_its_own_motion",
        the_demo_onto_itself_is_its_own_motion,
    ),
    ("maps_and_their_errors", maps_and_their_errors),
    (
        "robot_walking_on_the_soldier_faces_and_points_as_the_robot",
        robot_walking_on_the_soldier_faces_and_points_as_the_robot,
    ),
];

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
    let rig = sinew::Rig::build(m).unwrap();
    let mut f = sinew::Character::posing_only(&rig);
    f.pose(&rig, Some(0), t).unwrap();
    f.to_root.iter().map(|x| x.w_axis.truncate()).collect()
}

/// `p` turned 180° about +Y, as an M3D-convention model (the demo) is when written as glTF
/// (`sinew_formats::convert`'s module note).
fn half(p: glam::Vec3) -> glam::Vec3 {
    glam::Vec3::new(-p.x, p.y, -p.z)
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
    let demo = sinew_offline::demo::build();
    let walk = demo.find_clip("walk").unwrap();
    let mut demo_walk = demo.clone();
    demo_walk.clips = vec![demo.clips[walk].clone()];
    let (t0, t1) = demo.clips[walk].time_range();
    for k in 0..=6 {
        let t = t0 + (t1 - t0) * k as f32 / 6.0;
        for (a, b) in joints(&demo_walk, t).iter().zip(joints(&out, t)) {
            let a = half(*a);
            assert!((a - b).length() < 1e-5, "t={t}: {a} vs {b}");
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
            let a = half(*a);
            assert!(
                (a - b).length() < 1e-4,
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
    // A skeleton that is not a humanoid: the error says so and how to give a map.
    std::fs::write(
        d.join("odd.bvh"),
        "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n0 10 0\n",
    )
    .unwrap();
    let (ok, err) = sinew(&d, &["retarget", "odd.bvh", "demo", "out3.glb"]);
    assert!(
        !ok && err.contains("odd.bvh is not a humanoid")
            && err.contains("--print-map")
            && err.contains("--map map.json"),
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

/// Model matrices of clip `c` at `t`.
fn mats(m: &sinew::Model, c: usize, t: f32) -> Vec<glam::Mat4> {
    let rig = sinew::Rig::build(m).unwrap();
    let mut f = sinew::Character::posing_only(&rig);
    f.pose(&rig, Some(c), t).unwrap();
    f.to_root
}

fn robot_walking_on_the_soldier_faces_and_points_as_the_robot() -> Outcome {
    let robot_p = harness::shared_file("gltf/RobotExpressive/RobotExpressive.glb")?;
    let soldier_p = harness::shared_file("soldier/soldier.m3d")?;
    let map_p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/maps/robot_to_soldier.json");
    let d = temp("soldier");
    let out = d.join("walk.m3d");
    let (ok, err) = sinew(
        &d,
        &[
            "retarget",
            robot_p.to_str().unwrap(),
            soldier_p.to_str().unwrap(),
            out.to_str().unwrap(),
            "--clip",
            "Walking",
            "--map",
            map_p.to_str().unwrap(),
        ],
    );
    assert!(ok, "{err}");
    let robot = sinew_formats::read_gltf_file(&robot_p).unwrap();
    let soldier = sinew_formats::read_m3d_file(&soldier_p).unwrap();
    let walk = sinew_formats::read_m3d_file(&out).unwrap();
    let map: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&map_p).unwrap()).unwrap();
    let joint = |m: &sinew::Model, n: &str| {
        (0..m.skeleton.len())
            .filter(|b| m.skeleton.names[*b] == n)
            .find(|b| m.skins.iter().any(|s| s.joints.contains(b)))
            .or_else(|| m.skeleton.find(n))
            .unwrap()
    };
    let facing = |m: &[glam::Mat4], l: usize, r: usize| {
        let f = (m[l].w_axis - m[r].w_axis).truncate().cross(glam::Vec3::Y);
        glam::Vec3::new(f.x, 0.0, f.z).normalize()
    };
    // The soldier as its own clip faces, and every mapped thigh and shin as the robot's.
    let (sl, sr) = (
        soldier.skeleton.find("bone50").unwrap(),
        soldier.skeleton.find("bone54").unwrap(),
    );
    let own = facing(&mats(&soldier, 0, soldier.clips[0].start_time()), sl, sr);
    let c = robot.find_clip("Walking").unwrap();
    let (t0, t1) = robot.clips[c].time_range();
    let (rl, rr) = (joint(&robot, "UpperLeg.L"), joint(&robot, "UpperLeg.R"));
    // The robot's facing at the clip's start (the retarget turns from there onto the
    // soldier's own clip's facing).
    let robot_facing = facing(&mats(&robot, c, t0), rl, rr);
    let turn = glam::Quat::from_rotation_arc(robot_facing, own);
    for k in 0..=6 {
        let t = t0 + (t1 - t0) * k as f32 / 6.0;
        let (rm, sm) = (mats(&robot, c, t), mats(&walk, 0, t - t0));
        let f = facing(&sm, sl, sr);
        assert!(f.dot(own) > 0.9, "t={t}: faces {f}, its own clip {own}");
        for (thigh, shin) in [("bone50", "bone51"), ("bone54", "bone55")] {
            let (a, b) = (joint(&walk, thigh), joint(&walk, shin));
            let (ra, rb) = (
                joint(&robot, map[thigh].as_str().unwrap()),
                joint(&robot, map[shin].as_str().unwrap()),
            );
            let ds = turn * (rm[rb].w_axis - rm[ra].w_axis).truncate();
            let dt = (sm[b].w_axis - sm[a].w_axis).truncate();
            let angle = ds.angle_between(dt).to_degrees();
            assert!(
                angle < 1.0,
                "t={t} {thigh}->{shin}: {angle:.2}° from the robot's"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}
