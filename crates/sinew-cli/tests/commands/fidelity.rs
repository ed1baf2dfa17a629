//! Retargeted motion capture measured as an animator would, from sampled model-space joints
//! of the written file and of the source, with the bones found by the names the files'
//! authors gave them (not by the retargeter's map): at every frame, in each character's own
//! body frame, every limb segment points as the source's (with the feet left as the bones
//! put them: `--no-foot-lock`); with the feet pinned (the default), planted feet hold still
//! through the source's contacts, found here from its ankles, and every segment but the
//! legs' still points as the source's; limbs keep the target's lengths; a character
//! retargeted onto itself plays its own clip.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::Vec3;
use sinew_reference::harness;

use crate::run::sinew;
use harness::Outcome;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "retargeted_limbs_point_as_the_source_with_the_target_lengths",
        retargeted_limbs_point_as_the_source_with_the_target_lengths,
    ),
    (
        "a_character_retargeted_onto_itself_plays_its_own_clip",
        a_character_retargeted_onto_itself_plays_its_own_clip,
    ),
    (
        "retargeted_mocap_stands_on_the_ground_in_three_js",
        retargeted_mocap_stands_on_the_ground_in_three_js,
    ),
];

/// Worst angle between a target segment and the source's, in degrees.
const MAX_ANGLE: f32 = 3.0;
/// Largest change of a limb's length from the target's rest, as a share of it.
const MAX_STRETCH: f32 = 0.01;
/// How far the lowest vertex (three.js's skinned bounds) may be off the target's floor
/// where the source has a foot down, as a share of the target's height, at the median of
/// those frames. The ground is found from the joints, not the mesh: a sole that meets the
/// floor at another angle than the source's, or a toe's tip rolling off, stays within a
/// few percent of it.
const MAX_FLOOR_MEDIAN: f32 = 0.05;
/// The same at worst.
const MAX_FLOOR_WORST: f32 = 0.1;
/// Largest slide of a planted foot across the floor over one of the source's contacts, as
/// a share of the target's leg length.
const MAX_SLIDE: f32 = 0.01;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-fidelity-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A character's joints by its authors' names: the hips, the left and right upper legs
/// (across the hips: the body's facing), the neck's base (`None`: the file has no neck
/// bone; its head sits on the chest) and the head, and each limb as (upper, lower, end).
struct Body {
    hips: &'static str,
    thighs: [&'static str; 2],
    neck: Option<&'static str>,
    head: &'static str,
    /// Left arm, right arm, left leg, right leg: (upper, lower, end) joints.
    limbs: [[&'static str; 3]; 4],
}

/// The bodies, read from each file's bone names (the soldier's from its picture, as
/// `docs/maps/robot_to_soldier.json` has them).
fn body_of(file: &str) -> Body {
    match file {
        "bvh/cmu_131_02.bvh" => Body {
            hips: "Hips",
            thighs: ["LeftHip", "RightHip"],
            neck: Some("Neck"),
            head: "Head",
            limbs: [
                ["LeftShoulder", "LeftElbow", "LeftWrist"],
                ["RightShoulder", "RightElbow", "RightWrist"],
                ["LeftHip", "LeftKnee", "LeftAnkle"],
                ["RightHip", "RightKnee", "RightAnkle"],
            ],
        },
        "bvh/cmu_cc_005_01.bvh" => Body {
            hips: "CC_Base_Hip",
            thighs: ["CC_Base_L_Thigh", "CC_Base_R_Thigh"],
            neck: Some("CC_Base_NeckTwist01"),
            head: "CC_Base_Head",
            limbs: [
                ["CC_Base_L_Upperarm", "CC_Base_L_Forearm", "CC_Base_L_Hand"],
                ["CC_Base_R_Upperarm", "CC_Base_R_Forearm", "CC_Base_R_Hand"],
                ["CC_Base_L_Thigh", "CC_Base_L_Calf", "CC_Base_L_Foot"],
                ["CC_Base_R_Thigh", "CC_Base_R_Calf", "CC_Base_R_Foot"],
            ],
        },
        "gltf/CesiumMan/CesiumMan.glb" => Body {
            hips: "Skeleton_torso_joint_1",
            thighs: ["leg_joint_L_1", "leg_joint_R_1"],
            neck: Some("Skeleton_neck_joint_1"),
            head: "Skeleton_neck_joint_2",
            limbs: [
                // CesiumMan numbers its left arm from the hand.
                [
                    "Skeleton_arm_joint_L__4_",
                    "Skeleton_arm_joint_L__3_",
                    "Skeleton_arm_joint_L__2_",
                ],
                [
                    "Skeleton_arm_joint_R",
                    "Skeleton_arm_joint_R__2_",
                    "Skeleton_arm_joint_R__3_",
                ],
                ["leg_joint_L_1", "leg_joint_L_2", "leg_joint_L_3"],
                ["leg_joint_R_1", "leg_joint_R_2", "leg_joint_R_3"],
            ],
        },
        // The robot's legs end where its shins do (its feet are separate IK controls), its
        // forearms where the palms start.
        "gltf/RobotExpressive/RobotExpressive.glb" => Body {
            hips: "Body",
            thighs: ["UpperLeg.L", "UpperLeg.R"],
            neck: Some("Neck"),
            head: "Head",
            limbs: [
                ["UpperArm.L", "LowerArm.L", "Palm1.L"],
                ["UpperArm.R", "LowerArm.R", "Palm1.R"],
                ["UpperLeg.L", "LowerLeg.L", "LowerLeg.L_end"],
                ["UpperLeg.R", "LowerLeg.R", "LowerLeg.R_end"],
            ],
        },
        // Kenney's Maya character (Mixamo's names), an IK rig whose hips hang from a
        // `HipsCtrl` and whose feet have controls of their own.
        "fbx/maya_kenney_character_7700_binary.fbx" => Body {
            hips: "Hips",
            thighs: ["LeftUpLeg", "RightUpLeg"],
            neck: Some("Neck"),
            head: "Head",
            limbs: [
                ["LeftArm", "LeftForeArm", "LeftHand"],
                ["RightArm", "RightForeArm", "RightHand"],
                ["LeftUpLeg", "LeftLeg", "LeftFoot"],
                ["RightUpLeg", "RightLeg", "RightFoot"],
            ],
        },
        "soldier/soldier.m3d" => Body {
            hips: "bone2",
            thighs: ["bone50", "bone54"],
            neck: None,
            head: "bone7",
            limbs: [
                ["bone13", "bone14", "bone15"],
                ["bone32", "bone33", "bone34"],
                ["bone50", "bone51", "bone52"],
                ["bone54", "bone55", "bone56"],
            ],
        },
        _ => Body {
            hips: "hips",
            thighs: ["thigh_l", "thigh_r"],
            neck: Some("neck"),
            head: "head",
            limbs: [
                ["upperarm_l", "forearm_l", "hand_l"],
                ["upperarm_r", "forearm_r", "hand_r"],
                ["thigh_l", "shin_l", "foot_l"],
                ["thigh_r", "shin_r", "foot_r"],
            ],
        },
    }
}

/// The bone named `n` (a skin joint where several share the name, as glTF mesh nodes do).
fn bone(m: &sinew::Model, n: &str) -> usize {
    let named = || (0..m.skeleton.len()).filter(|&b| m.skeleton.names[b] == n);
    named()
        .find(|b| m.skins.iter().any(|s| s.joints.contains(b)))
        .or_else(|| named().next())
        .unwrap_or_else(|| panic!("no bone {n}"))
}

/// Model-space joint positions of `m`'s clip 0 at each of `times` (`None`: the rest pose).
fn poses(m: &sinew::Model, times: Option<&[f32]>) -> Vec<Vec<Vec3>> {
    let rig = sinew::Rig::build(m).unwrap();
    let mut c = sinew::Character::posing_only(&rig);
    let mut at = |clip, t| {
        c.pose(&rig, clip, t).unwrap();
        c.to_root.iter().map(|x| x.w_axis.truncate()).collect()
    };
    match times {
        Some(ts) => ts.iter().map(|&t| at(Some(0), t)).collect(),
        None => vec![at(None, 0.0)],
    }
}

/// The segments compared, by name, each a pair of joint names on the source and on the
/// target: the limbs, the spine (hips to the neck's base, or to the head where either has
/// no neck) and the neck (where both have one).
fn segments(s: &Body, t: &Body) -> Vec<(String, [&'static str; 2], [&'static str; 2])> {
    let mut out = Vec::new();
    let limb = ["left arm", "right arm", "left leg", "right leg"];
    for (k, limb) in limb.iter().enumerate() {
        let names = if k < 2 {
            ["upper arm", "forearm"]
        } else {
            ["thigh", "shin"]
        };
        for (j, part) in names.iter().enumerate() {
            out.push((
                format!("{limb} {part}"),
                [s.limbs[k][j], s.limbs[k][j + 1]],
                [t.limbs[k][j], t.limbs[k][j + 1]],
            ));
        }
    }
    match (s.neck, t.neck) {
        (Some(ns), Some(nt)) => {
            out.push(("spine".into(), [s.hips, ns], [t.hips, nt]));
            out.push(("neck".into(), [ns, s.head], [nt, t.head]));
        }
        _ => out.push(("spine".into(), [s.hips, s.head], [t.hips, t.head])),
    }
    out
}

/// `v` in the body frame of the pose `p` of `m` (+X left, +Y up, +Z forward): up is `up`
/// (the file's up axis: +Y for BVH and glTF), forward is across the upper legs from right
/// to left crossed with up, flattened.
fn in_body(m: &sinew::Model, b: &Body, p: &[Vec3], up: Vec3, v: Vec3) -> Vec3 {
    let across = p[bone(m, b.thighs[0])] - p[bone(m, b.thighs[1])];
    let forward = across.cross(up);
    let forward = (forward - up * forward.dot(up)).normalize();
    let left = up.cross(forward);
    Vec3::new(v.dot(left), v.dot(up), v.dot(forward))
}

/// The source's foot contacts found from its ankles (by the authors' names): runs of at
/// least 0.1 s where an ankle is within 3 % of the leg's length of the lowest it goes and
/// moves across the floor (+Y up) slower than 15 % of the leg a second; each as (limb of
/// [`Body::limbs`], first frame, last frame).
fn contacts(
    source: &sinew::Model,
    bs: &Body,
    src: &[Vec<Vec3>],
    times: &[f32],
) -> Vec<(usize, usize, usize)> {
    let flat = |v: Vec3| glam::Vec2::new(v.x, v.z);
    let mut out = Vec::new();
    for k in [2, 3] {
        let [h, kn, a] = bs.limbs[k].map(|n| bone(source, n));
        let leg = src[0][h].distance(src[0][kn]) + src[0][kn].distance(src[0][a]);
        let lowest = src.iter().map(|p| p[a].y).fold(f32::INFINITY, f32::min);
        let n = times.len();
        let planted = |f: usize| {
            let (x, y) = (f.saturating_sub(1), (f + 1).min(n - 1));
            let speed = flat(src[y][a] - src[x][a]).length() / (times[y] - times[x]);
            src[f][a].y - lowest <= 0.03 * leg && speed <= 0.15 * leg
        };
        let mut f = 0;
        while f < n {
            if !planted(f) {
                f += 1;
                continue;
            }
            let first = f;
            while f + 1 < n && planted(f + 1) {
                f += 1;
            }
            if times[f] - times[first] >= 0.1 {
                out.push((k, first, f));
            }
            f += 1;
        }
    }
    out
}

/// The largest slide of the target's ankle across the floor over any of the source's
/// `contacts` (the farthest from where it was at the contact's first frame, as a share of
/// the target's leg).
fn slide_in_contacts(
    contacts: &[(usize, usize, usize)],
    (result, bt, out): (&sinew::Model, &Body, &[Vec<Vec3>]),
    rest_t: &[Vec3],
) -> f32 {
    let flat = |v: Vec3| glam::Vec2::new(v.x, v.z);
    let mut worst = 0.0f32;
    for &(k, first, last) in contacts {
        let [h, kn, a] = bt.limbs[k].map(|n| bone(result, n));
        let leg = rest_t[h].distance(rest_t[kn]) + rest_t[kn].distance(rest_t[a]);
        for g in first..=last {
            worst = worst.max(flat(out[g][a] - out[first][a]).length() / leg);
        }
    }
    worst
}

/// `sinew retarget SOURCE TARGET OUT --force`, `target` a shared file or `demo`.
fn retarget(source: &Path, target: &str, out: &Path, extra: &[&str]) {
    let t = if target == "demo" {
        "demo".to_string()
    } else {
        harness::shared_file(target)
            .unwrap()
            .to_string_lossy()
            .into_owned()
    };
    let (ok, _, err) = sinew(
        &[
            "retarget",
            source.to_str().unwrap(),
            &t,
            out.to_str().unwrap(),
            "--force",
        ]
        .into_iter()
        .chain(extra.iter().copied())
        .collect::<Vec<_>>(),
    );
    assert!(ok, "{} -> {target}: {err}", source.display());
}

fn retargeted_limbs_point_as_the_source_with_the_target_lengths() -> Outcome {
    let d = temp("limbs");
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for src_file in ["bvh/cmu_131_02.bvh", "bvh/cmu_cc_005_01.bvh"] {
        let src_path = harness::shared_file(src_file)?;
        let source = sinew_formats::load(&src_path).unwrap();
        let (t0, t1) = source.clips[0].time_range();
        let rate = source.clips[0].frame_rate.unwrap();
        let frames = ((t1 - t0) * rate).round() as usize + 1;
        let times: Vec<f32> = (0..frames).map(|k| t0 + k as f32 / rate).collect();
        let src_poses = poses(&source, Some(&times));
        let bs = body_of(src_file);
        let planted = contacts(&source, &bs, &src_poses, &times);
        assert!(
            planted.len() >= 5,
            "{src_file}: only {} foot contacts found",
            planted.len()
        );
        for tgt_file in [
            "gltf/CesiumMan/CesiumMan.glb",
            "gltf/RobotExpressive/RobotExpressive.glb",
            "fbx/maya_kenney_character_7700_binary.fbx",
            "soldier/soldier.m3d",
            "demo",
        ] {
            for lock in [false, true] {
                let out = d.join("out.glb");
                retarget(
                    &src_path,
                    tgt_file,
                    &out,
                    if lock { &[] } else { &["--no-foot-lock"] },
                );
                let result = sinew_formats::load(&out).unwrap();
                let bt = body_of(tgt_file);
                // The written clip keeps the source's key times.
                let out_poses = poses(&result, Some(&times));
                let rest = &poses(&result, None)[0];
                let mut worst: Vec<(String, f32, usize)> = Vec::new();
                let mut stretch = 0.0f32;
                for (name, [sa, sb], [ta, tb]) in segments(&bs, &bt) {
                    let (sa, sb) = (bone(&source, sa), bone(&source, sb));
                    let (ta, tb) = (bone(&result, ta), bone(&result, tb));
                    let rest_len = rest[ta].distance(rest[tb]);
                    let mut w = (0.0f32, 0);
                    for (f, (p, q)) in src_poses.iter().zip(&out_poses).enumerate() {
                        let vs = in_body(&source, &bs, p, Vec3::Y, p[sb] - p[sa]);
                        let vt = in_body(&result, &bt, q, Vec3::Y, q[tb] - q[ta]);
                        let angle = vs.angle_between(vt).to_degrees();
                        if angle > w.0 {
                            w = (angle, f);
                        }
                        if !name.starts_with("spine") {
                            stretch = stretch.max((q[ta].distance(q[tb]) / rest_len - 1.0).abs());
                        }
                    }
                    worst.push((name, w.0, w.1));
                }
                // The robot's feet are IK controls hung from its armature's root: they stay on
                // the ankles.
                let mut feet_off = 0.0f32;
                if tgt_file.contains("RobotExpressive") {
                    let sk = &result.skeleton;
                    let control = |n: &str| {
                        (0..sk.len())
                            .find(|&b| {
                                sk.names[b] == n
                                    && sk.parents[b].is_some_and(|p| sk.names[p] == "Bone")
                            })
                            .unwrap()
                    };
                    for (foot, hip, ankle) in [
                        ("Foot.L", "UpperLeg.L", "LowerLeg.L_end"),
                        ("Foot.R", "UpperLeg.R", "LowerLeg.R_end"),
                    ] {
                        let (f, a) = (control(foot), bone(&result, ankle));
                        let leg = rest[bone(&result, hip)].distance(rest[a]);
                        for q in &out_poses {
                            feet_off = feet_off.max(q[f].distance(q[a]) / leg);
                        }
                    }
                    if feet_off > 0.01 {
                        failures.push(format!(
                        "{src_file} -> {tgt_file}: the feet leave the ankles by {:.1} % of the leg",
                        100.0 * feet_off
                    ));
                    }
                }
                let slide = slide_in_contacts(&planted, (&result, &bt, &out_poses), rest);
                let contacts = planted.len();
                if lock && slide > MAX_SLIDE {
                    failures.push(format!(
                        "{src_file} -> {tgt_file}: a planted foot slides {:.2} % of the leg",
                        100.0 * slide
                    ));
                }
                let line = format!(
                    "{src_file} -> {tgt_file}{}: planted feet slide at most {:.2} % of the leg over {contacts} contacts; worst {}; limbs within {:.2} % of their rest length",
                    if lock { "" } else { " (--no-foot-lock)" },
                    100.0 * slide,
                    worst
                        .iter()
                        .map(|(n, a, f)| format!("{n} {a:.1}° (frame {f})"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    100.0 * stretch
                );
                // Pinned feet bend the legs away from the source's during contacts, by design:
                // there every other segment is held to the bound.
                let held = |n: &str| !lock || !n.contains("leg");
                if worst.iter().any(|w| held(&w.0) && w.1 > MAX_ANGLE) || stretch > MAX_STRETCH {
                    failures.push(line.clone());
                }
                report.push(line);
            }
        }
    }
    println!("{}", report.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}

fn a_character_retargeted_onto_itself_plays_its_own_clip() -> Outcome {
    let d = temp("itself");
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for file in [
        "gltf/CesiumMan/CesiumMan.glb",
        "gltf/RobotExpressive/RobotExpressive.glb",
        "fbx/maya_kenney_character_7700_binary.fbx",
        "soldier/soldier.m3d",
        "demo",
    ] {
        let (path, model) = if file == "demo" {
            let p = d.join("demo.glb");
            let demo = sinew_formats::convert::to_right_handed(&sinew_offline::demo::build());
            std::fs::write(
                &p,
                sinew_formats::write_glb(&demo, &mut Vec::new()).unwrap(),
            )
            .unwrap();
            (p, demo)
        } else {
            let p = harness::shared_file(file)?;
            let m = sinew_formats::load(&p).unwrap();
            (p, m)
        };
        let out = d.join("out.glb");
        let (ok, _, err) = sinew(&[
            "retarget",
            path.to_str().unwrap(),
            path.to_str().unwrap(),
            out.to_str().unwrap(),
            "--clip",
            &model.clips[0].name,
            "--force",
        ]);
        assert!(ok, "{file} onto itself: {err}");
        // The written file read back against the source read the same way (an M3D or FBX
        // source written as GLB too: M3D's numbers are turned into glTF's on writing).
        let source = if file.ends_with(".m3d") || file.ends_with(".fbx") {
            let p = d.join("source.glb");
            let (ok, _, err) = sinew(&["convert", path.to_str().unwrap(), p.to_str().unwrap()]);
            assert!(ok, "{err}");
            sinew_formats::load(&p).unwrap()
        } else {
            sinew_formats::load(&path).unwrap()
        };
        let result = sinew_formats::load(&out).unwrap();
        let (t0, t1) = source.clips[0].time_range();
        let times: Vec<f32> = (0..=100)
            .map(|k| t0 + (t1 - t0) * k as f32 / 100.0)
            .collect();
        let (ps, pt) = (poses(&source, Some(&times)), poses(&result, Some(&times)));
        let rest = &poses(&source, None)[0];
        let (lo, hi) = rest
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
        let size = (hi - lo).max_element();
        let joints: Vec<usize> = (0..source.skeleton.len())
            .filter(|b| source.skins.iter().any(|s| s.joints.contains(b)))
            .collect();
        assert!(
            joints.len() >= 10,
            "{file}: only {} skin joints",
            joints.len()
        );
        let mut worst = (0.0f32, String::new());
        for (p, q) in ps.iter().zip(&pt) {
            for &j in &joints {
                let e = p[j].distance(q[j]) / size;
                if e > worst.0 {
                    worst = (e, source.skeleton.names[j].clone());
                }
            }
        }
        let line = format!(
            "{file} onto itself: joints off by at most {:.3} % of its size ({})",
            100.0 * worst.0,
            worst.1
        );
        if worst.0 > 0.001 {
            failures.push(line.clone());
        }
        report.push(line);
    }
    println!("{}", report.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}

/// `scripts/three-reference/bounds.mjs` where node and three.js are installed, or why not.
fn three_bounds() -> Result<PathBuf, harness::Skip> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scripts/three-reference");
    if !dir.join("node_modules/three").exists() {
        return Err(harness::Skip(format!(
            "three.js is not installed (run `npm ci` in {})",
            dir.display()
        )));
    }
    match Command::new("node").arg("--version").output() {
        Ok(o) if o.status.success() => Ok(dir.join("bounds.mjs")),
        _ => Err(harness::Skip("node is not installed".into())),
    }
}

/// three.js's world-space bounds (min, max) of every vertex of `file` in clip `clip` (-1:
/// the rest pose) at each of `times`.
fn bounds(script: &Path, file: &Path, clip: i32, times: &[f32]) -> Vec<(Vec3, Vec3)> {
    let o = Command::new("node")
        .arg(script)
        .arg(file)
        .arg(clip.to_string())
        .args(times.iter().map(|t| t.to_string()))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "three.js: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let vec = |x: &serde_json::Value| {
        let a: Vec<f32> = (x.as_array().unwrap().iter())
            .map(|c| c.as_f64().unwrap() as f32)
            .collect();
        Vec3::new(a[0], a[1], a[2])
    };
    (v["frames"].as_array().unwrap().iter())
        .map(|f| (vec(&f["min"]), vec(&f["max"])))
        .collect()
}

fn retargeted_mocap_stands_on_the_ground_in_three_js() -> Outcome {
    let script = three_bounds()?;
    let d = temp("three");
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for src_file in ["bvh/cmu_131_02.bvh", "bvh/cmu_cc_005_01.bvh"] {
        let src_path = harness::shared_file(src_file)?;
        let source = sinew_formats::load(&src_path).unwrap();
        let (t0, t1) = source.clips[0].time_range();
        let rate = source.clips[0].frame_rate.unwrap();
        let frames = ((t1 - t0) * rate).round() as usize + 1;
        let times: Vec<f32> = (0..frames).map(|k| t0 + k as f32 / rate).collect();
        let bs = body_of(src_file);
        let planted = contacts(&source, &bs, &poses(&source, Some(&times)), &times);
        // Frames where the source has a foot down, some of each contact.
        let mut down: Vec<f32> = planted
            .iter()
            .flat_map(|&(_, a, b)| [a, (a + b) / 2, b])
            .map(|f| times[f])
            .collect();
        down.sort_by(f32::total_cmp);
        down.dedup();
        for tgt_file in [
            "gltf/CesiumMan/CesiumMan.glb",
            "gltf/RobotExpressive/RobotExpressive.glb",
            "fbx/maya_kenney_character_7700_binary.fbx",
            "soldier/soldier.m3d",
            "demo",
        ] {
            let out = d.join("out.glb");
            retarget(&src_path, tgt_file, &out, &[]);
            let (lo, hi) = bounds(&script, &out, -1, &[0.0])[0];
            let height = hi.y - lo.y;
            let mut gaps: Vec<f32> = (bounds(&script, &out, 0, &down).iter())
                .map(|(min, _)| ((min.y - lo.y) / height).abs())
                .collect();
            assert!(
                gaps.len() >= 10,
                "{src_file}: only {} frames with a foot down",
                gaps.len()
            );
            gaps.sort_by(f32::total_cmp);
            let (median, worst) = (gaps[gaps.len() / 2], gaps[gaps.len() - 1]);
            let line = format!(
                "{src_file} -> {tgt_file}: with a source foot down ({} frames), the lowest vertex is off the rest pose's floor by {:.2} % of the height (median), {:.2} % at worst",
                gaps.len(),
                100.0 * median,
                100.0 * worst
            );
            if median > MAX_FLOOR_MEDIAN || worst > MAX_FLOOR_WORST {
                failures.push(line.clone());
            }
            report.push(line);
        }
    }
    println!("{}", report.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}
