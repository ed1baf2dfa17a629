//! Humanoids recognised in real skeletons (`sinew info --humanoid --json`), checked against
//! what the files' authors called the bones (CMU's two releases, Reallusion's Character
//! Creator rig, CesiumMan, RobotExpressive, Kenney's Maya character, the demo) and, for the
//! book's soldier whose bones have no names, against a map written by hand from its
//! picture (`docs/maps/robot_to_soldier.json`); a four-legged skeleton and a skeleton
//! without a head refused with what to do; a printed map read back by `--map`.

use std::path::{Path, PathBuf};

use serde_json::Value;
use sinew_reference::harness;

use crate::run::sinew;
use harness::Outcome;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "humanoids_are_recognised_as_their_authors_named_them",
        humanoids_are_recognised_as_their_authors_named_them,
    ),
    (
        "the_fox_and_a_headless_skeleton_are_refused",
        the_fox_and_a_headless_skeleton_are_refused,
    ),
    (
        "a_printed_map_read_back_gives_the_same_result",
        a_printed_map_read_back_gives_the_same_result,
    ),
    (
        "retargeted_mocap_stands_on_the_floor_and_travels_as_the_source",
        retargeted_mocap_stands_on_the_floor_and_travels_as_the_source,
    ),
    (
        "retarget_options_move_the_root_pin_the_feet_and_set_units",
        retarget_options_move_the_root_pin_the_feet_and_set_units,
    ),
];

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-humanoid-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `(slot, bone name)` of each bone `sinew info --humanoid --json` recognises in `model`
/// (`None`: the demo), and the required slots it says are missing.
fn recognised(model: Option<&Path>) -> (Vec<(String, String)>, Vec<String>) {
    let mut args = vec!["info", "--humanoid", "--json"];
    let path;
    if let Some(m) = model {
        path = m.to_string_lossy().into_owned();
        args.insert(1, &path);
    }
    let (ok, out, err) = sinew(&args);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let h = &v["humanoid"];
    assert!(h["error"].is_null(), "{model:?}: {}", h["error"]);
    let bones = (h["bones"].as_array().unwrap().iter())
        .map(|b| {
            (
                b["slot"].as_str().unwrap().to_string(),
                b["bone"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let missing = (h["missing"].as_array().unwrap().iter())
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    (bones, missing)
}

/// The bones each file's authors named for each slot (read from the files by eye).
fn expectations(soldier_map: &Value) -> Vec<(&'static str, Vec<(&'static str, String)>)> {
    let named = |pairs: &[(&'static str, &str)]| -> Vec<(&'static str, String)> {
        pairs.iter().map(|(s, b)| (*s, b.to_string())).collect()
    };
    // The soldier: the hand-made map's soldier bone for each robot bone named so.
    let soldier_bone = |robot: &str| -> String {
        (soldier_map.as_object().unwrap().iter())
            .find(|(_, r)| r.as_str() == Some(robot))
            .map(|(s, _)| s.clone())
            .unwrap()
    };
    let soldier: Vec<(&'static str, String)> = [
        ("hips", "Hips"),
        ("head", "Head"),
        ("upper_leg_l", "UpperLeg.L"),
        ("lower_leg_l", "LowerLeg.L"),
        ("foot_l", "Foot.L"),
        ("upper_leg_r", "UpperLeg.R"),
        ("lower_leg_r", "LowerLeg.R"),
        ("foot_r", "Foot.R"),
        ("upper_arm_l", "UpperArm.L"),
        ("lower_arm_l", "LowerArm.L"),
        ("upper_arm_r", "UpperArm.R"),
        ("lower_arm_r", "LowerArm.R"),
    ]
    .iter()
    .map(|(s, r)| (*s, soldier_bone(r)))
    .collect();
    let cmu = named(&[
        ("hips", "Hips"),
        ("head", "Head"),
        ("upper_leg_l", "LeftHip"),
        ("lower_leg_l", "LeftKnee"),
        ("foot_l", "LeftAnkle"),
        ("upper_leg_r", "RightHip"),
        ("lower_leg_r", "RightKnee"),
        ("foot_r", "RightAnkle"),
        ("upper_arm_l", "LeftShoulder"),
        ("lower_arm_l", "LeftElbow"),
        ("hand_l", "LeftWrist"),
        ("upper_arm_r", "RightShoulder"),
        ("lower_arm_r", "RightElbow"),
        ("hand_r", "RightWrist"),
    ]);
    let cc = named(&[
        ("hips", "CC_Base_Hip"),
        ("head", "CC_Base_Head"),
        ("upper_leg_l", "CC_Base_L_Thigh"),
        ("lower_leg_l", "CC_Base_L_Calf"),
        ("foot_l", "CC_Base_L_Foot"),
        ("upper_leg_r", "CC_Base_R_Thigh"),
        ("lower_leg_r", "CC_Base_R_Calf"),
        ("foot_r", "CC_Base_R_Foot"),
        ("upper_arm_l", "CC_Base_L_Upperarm"),
        ("lower_arm_l", "CC_Base_L_Forearm"),
        ("hand_l", "CC_Base_L_Hand"),
        ("upper_arm_r", "CC_Base_R_Upperarm"),
        ("lower_arm_r", "CC_Base_R_Forearm"),
        ("hand_r", "CC_Base_R_Hand"),
    ]);
    vec![
        ("bvh/cmu_131_02.bvh", cmu.clone()),
        ("bvh/cmu_131_02_metres.bvh", cmu),
        ("bvh/cmu_cc_001_01.bvh", cc.clone()),
        ("bvh/cmu_cc_005_01.bvh", cc),
        (
            "gltf/CesiumMan/CesiumMan.glb",
            named(&[
                ("hips", "Skeleton_torso_joint_1"),
                ("head", "Skeleton_neck_joint_2"),
                ("upper_leg_l", "leg_joint_L_1"),
                ("lower_leg_l", "leg_joint_L_2"),
                ("foot_l", "leg_joint_L_3"),
                ("upper_leg_r", "leg_joint_R_1"),
                ("lower_leg_r", "leg_joint_R_2"),
                ("foot_r", "leg_joint_R_3"),
                // CesiumMan numbers its left arm from the hand.
                ("upper_arm_l", "Skeleton_arm_joint_L__4_"),
                ("lower_arm_l", "Skeleton_arm_joint_L__3_"),
                ("hand_l", "Skeleton_arm_joint_L__2_"),
                ("upper_arm_r", "Skeleton_arm_joint_R"),
                ("lower_arm_r", "Skeleton_arm_joint_R__2_"),
                ("hand_r", "Skeleton_arm_joint_R__3_"),
            ]),
        ),
        (
            "gltf/RobotExpressive/RobotExpressive.glb",
            named(&[
                ("neck", "Neck"),
                ("head", "Head"),
                ("upper_leg_l", "UpperLeg.L"),
                ("lower_leg_l", "LowerLeg.L"),
                ("upper_leg_r", "UpperLeg.R"),
                ("lower_leg_r", "LowerLeg.R"),
                ("upper_arm_l", "UpperArm.L"),
                ("lower_arm_l", "LowerArm.L"),
                ("upper_arm_r", "UpperArm.R"),
                ("lower_arm_r", "LowerArm.R"),
            ]),
        ),
        (
            "fbx/maya_kenney_character_7700_binary.fbx",
            named(&[
                ("head", "Head"),
                ("upper_leg_l", "LeftUpLeg"),
                ("lower_leg_l", "LeftLeg"),
                ("foot_l", "LeftFoot"),
                ("upper_leg_r", "RightUpLeg"),
                ("lower_leg_r", "RightLeg"),
                ("foot_r", "RightFoot"),
                ("upper_arm_l", "LeftArm"),
                ("lower_arm_l", "LeftForeArm"),
                ("hand_l", "LeftHand"),
                ("upper_arm_r", "RightArm"),
                ("lower_arm_r", "RightForeArm"),
                ("hand_r", "RightHand"),
            ]),
        ),
        ("soldier/soldier.m3d", soldier),
    ]
}

fn humanoids_are_recognised_as_their_authors_named_them() -> Outcome {
    let map_path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/maps/robot_to_soldier.json");
    let soldier_map: Value =
        serde_json::from_str(&std::fs::read_to_string(map_path).unwrap()).unwrap();
    let mut wrong = Vec::new();
    for (file, expected) in expectations(&soldier_map) {
        let path = harness::shared_file(file)?;
        let (bones, missing) = recognised(Some(&path));
        assert!(missing.is_empty(), "{file}: missing {missing:?}");
        for (slot, bone) in expected {
            let got = bones
                .iter()
                .find(|(s, _)| s == slot)
                .map(|(_, b)| b.as_str());
            if got != Some(bone.as_str()) {
                wrong.push(format!("{file}: {slot} is {got:?}, its authors' {bone}"));
            }
        }
    }
    // The demo, by its own bone names.
    let (bones, missing) = recognised(None);
    assert!(missing.is_empty(), "demo: missing {missing:?}");
    for (slot, bone) in [
        ("upper_leg_l", "thigh_l"),
        ("foot_r", "foot_r"),
        ("upper_arm_l", "upperarm_l"),
        ("hand_r", "hand_r"),
        ("head", "head"),
    ] {
        if !bones.iter().any(|(s, b)| s == slot && b == bone) {
            wrong.push(format!("demo: {slot} is not {bone}"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    Ok(())
}

fn the_fox_and_a_headless_skeleton_are_refused() -> Outcome {
    let fox = harness::shared_file("gltf/Fox/Fox.glb")?;
    let cesium = harness::shared_file("gltf/CesiumMan/CesiumMan.glb")?;
    let d = temp("refused");
    let out = d.join("out.glb");
    let (ok, _, err) = sinew(&[
        "retarget",
        fox.to_str().unwrap(),
        cesium.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert!(!ok && !out.exists(), "the Fox was retargeted: {err}");
    assert!(
        err.contains("Fox.glb is not a humanoid") && err.contains("--map"),
        "{err}"
    );
    // The demo with its neck and head folded into the chest (at rest and in every clip):
    // no head to find.
    let mut headless = sinew_offline::demo::build();
    for name in ["neck", "head", "jaw"] {
        let b = headless.skeleton.find(name).unwrap();
        headless.skeleton.rest[b].translation = glam::Vec3::ZERO;
        for clip in &mut headless.clips {
            for v in &mut clip.tracks[b].translation.values {
                *v = glam::Vec3::ZERO;
            }
        }
    }
    let file = d.join("headless.glb");
    let headless = sinew_formats::convert::to_right_handed(&headless);
    let glb = sinew_formats::write_glb(&headless, &mut Vec::new()).unwrap();
    std::fs::write(&file, glb).unwrap();
    let args = |extra: &[&'static str]| {
        let mut a = vec![
            "retarget".to_string(),
            file.to_string_lossy().into_owned(),
            "demo".to_string(),
            out.to_string_lossy().into_owned(),
        ];
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: Vec<String>| sinew(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (ok, _, err) = run(args(&[]));
    assert!(
        !ok && !out.exists(),
        "a headless skeleton was retargeted: {err}"
    );
    assert!(
        err.contains("the source")
            && err.contains("has no humanoid head")
            && err.contains("--allow-partial"),
        "{err}"
    );
    let (ok, _, err) = run(args(&["--allow-partial"]));
    assert!(ok && out.exists(), "{err}");
    assert!(err.contains("warning: the source has no head"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}

fn a_printed_map_read_back_gives_the_same_result() -> Outcome {
    let cmu = harness::shared_file("bvh/cmu_131_02.bvh")?;
    let cesium = harness::shared_file("gltf/CesiumMan/CesiumMan.glb")?;
    let d = temp("printed");
    let (s, t) = (cmu.to_str().unwrap(), cesium.to_str().unwrap());
    let (ok, map, err) = sinew(&["retarget", "--print-map", s, t]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&map).unwrap();
    let thigh = &v["leg_joint_L_1"];
    assert_eq!(thigh["source"], "LeftHip", "{map}");
    assert_eq!(thigh["slot"], "upper_leg_l", "{map}");
    assert_eq!(thigh["found"]["source"], "structure", "{map}");
    let map_file = d.join("map.json");
    std::fs::write(&map_file, &map).unwrap();
    let (a, b) = (d.join("auto.glb"), d.join("given.glb"));
    let (ok, _, err) = sinew(&["retarget", s, t, a.to_str().unwrap()]);
    assert!(ok, "{err}");
    let (ok, _, err) = sinew(&[
        "retarget",
        s,
        t,
        b.to_str().unwrap(),
        "--map",
        map_file.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
        "the printed map read back retargets differently"
    );
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}

/// A character's bones by its authors' names: the hips, both legs (thigh, knee, ankle) and
/// the foot joints that stand on the floor (left and right ankles, then left and right toes).
struct Legs {
    hips: &'static str,
    legs: [[&'static str; 3]; 2],
    feet: [&'static str; 4],
}

fn legs_of(file: &str) -> Legs {
    match file {
        "bvh/cmu_131_02.bvh" => Legs {
            hips: "Hips",
            legs: [
                ["LeftHip", "LeftKnee", "LeftAnkle"],
                ["RightHip", "RightKnee", "RightAnkle"],
            ],
            feet: ["LeftAnkle", "RightAnkle", "LeftToe", "RightToe"],
        },
        "bvh/cmu_cc_005_01.bvh" => Legs {
            hips: "CC_Base_Hip",
            legs: [
                ["CC_Base_L_Thigh", "CC_Base_L_Calf", "CC_Base_L_Foot"],
                ["CC_Base_R_Thigh", "CC_Base_R_Calf", "CC_Base_R_Foot"],
            ],
            feet: [
                "CC_Base_L_Foot",
                "CC_Base_R_Foot",
                "CC_Base_L_ToeBase",
                "CC_Base_R_ToeBase",
            ],
        },
        "gltf/CesiumMan/CesiumMan.glb" => Legs {
            hips: "Skeleton_torso_joint_1",
            legs: [
                ["leg_joint_L_1", "leg_joint_L_2", "leg_joint_L_3"],
                ["leg_joint_R_1", "leg_joint_R_2", "leg_joint_R_3"],
            ],
            feet: [
                "leg_joint_L_3",
                "leg_joint_R_3",
                "leg_joint_L_5",
                "leg_joint_R_5",
            ],
        },
        // The soldier's legs as the hand-made map has them, each foot's one child its toe.
        "soldier/soldier.m3d" => Legs {
            hips: "bone2",
            legs: [
                ["bone50", "bone51", "bone52"],
                ["bone54", "bone55", "bone56"],
            ],
            feet: ["bone52", "bone56", "bone53", "bone57"],
        },
        _ => Legs {
            hips: "hips",
            legs: [
                ["thigh_l", "shin_l", "foot_l"],
                ["thigh_r", "shin_r", "foot_r"],
            ],
            feet: ["foot_l", "foot_r", "toe_l", "toe_r"],
        },
    }
}

/// Where `m`'s feet stand in its clip 0 (+Y up): the median, over every frame where an ankle
/// is planted (within 3 % of the leg's length of the lowest it goes, moving across the floor
/// slower than 15 % of the leg a second), of the lower of that ankle and its toe. Motion
/// capture's feet need not go lowest where they stand: a toe dips, the floor is uneven.
fn planted_floor(m: &sinew::Model, l: &Legs) -> f32 {
    let rig = sinew::Rig::build(m).unwrap();
    let mut c = sinew::Character::posing_only(&rig);
    let (t0, t1) = m.clips[0].time_range();
    let rate = m.clips[0].frame_rate.unwrap_or(60.0);
    let n = ((t1 - t0) * rate).round() as usize + 1;
    let times: Vec<f32> = (0..n).map(|k| t0 + k as f32 / rate).collect();
    let poses: Vec<Vec<glam::Vec3>> = (times.iter())
        .map(|&t| {
            c.pose(&rig, Some(0), t).unwrap();
            c.to_root.iter().map(|x| x.w_axis.truncate()).collect()
        })
        .collect();
    let find = |name: &str| m.skeleton.find(name).unwrap();
    let mut heights = Vec::new();
    for k in 0..2 {
        let [hip, knee, ankle] = l.legs[k].map(find);
        let toe = find(l.feet[2 + k]);
        let p0 = &poses[0];
        let leg = p0[hip].distance(p0[knee]) + p0[knee].distance(p0[ankle]);
        let low = poses
            .iter()
            .map(|p| p[ankle].y)
            .fold(f32::INFINITY, f32::min);
        for f in 0..n {
            let (a, b) = (f.saturating_sub(1), (f + 1).min(n - 1));
            let d = poses[b][ankle] - poses[a][ankle];
            let speed = glam::Vec2::new(d.x, d.z).length() / (times[b] - times[a]);
            if poses[f][ankle].y - low <= 0.03 * leg && speed <= 0.15 * leg {
                heights.push(poses[f][ankle].y.min(poses[f][toe].y));
            }
        }
    }
    heights.sort_by(f32::total_cmp);
    heights[heights.len() / 2]
}

/// Model-space joint positions of `m` in clip `clip` at `t` (`None`: the rest pose).
fn joints_at(m: &sinew::Model, clip: Option<usize>, t: f32) -> Vec<glam::Vec3> {
    let rig = sinew::Rig::build(m).unwrap();
    let mut c = sinew::Character::posing_only(&rig);
    c.pose(&rig, clip, t).unwrap();
    c.to_root.iter().map(|x| x.w_axis.truncate()).collect()
}

fn retargeted_mocap_stands_on_the_floor_and_travels_as_the_source() -> Outcome {
    let d = temp("floor");
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for src_file in ["bvh/cmu_131_02.bvh", "bvh/cmu_cc_005_01.bvh"] {
        let src_path = harness::shared_file(src_file)?;
        let source = sinew_formats::load(&src_path).unwrap();
        for tgt_file in [
            "gltf/CesiumMan/CesiumMan.glb",
            "soldier/soldier.m3d",
            "demo",
        ] {
            let tgt_arg = if tgt_file == "demo" {
                "demo".to_string()
            } else {
                harness::shared_file(tgt_file)?
                    .to_string_lossy()
                    .into_owned()
            };
            let out = d.join("out.glb");
            let (ok, _, err) = sinew(&[
                "retarget",
                src_path.to_str().unwrap(),
                &tgt_arg,
                out.to_str().unwrap(),
                "--force",
            ]);
            assert!(ok, "{src_file} -> {tgt_file}: {err}");
            let result = sinew_formats::load(&out).unwrap();
            let (ls, lt) = (legs_of(src_file), legs_of(tgt_file));
            let bone = |m: &sinew::Model, n: &str| {
                (0..m.skeleton.len())
                    .filter(|&b| m.skeleton.names[b] == n)
                    .find(|b| m.skins.is_empty() || m.skins.iter().any(|s| s.joints.contains(b)))
                    .unwrap_or_else(|| panic!("no bone {n}"))
            };
            let leg_length = |m: &sinew::Model, l: &Legs, p: &[glam::Vec3]| {
                l.legs
                    .iter()
                    .map(|[a, b, c]| {
                        let (a, b, c) = (bone(m, a), bone(m, b), bone(m, c));
                        p[a].distance(p[b]) + p[b].distance(p[c])
                    })
                    .sum::<f32>()
                    / 2.0
            };
            // Both files are +Y up (BVH and glTF by their conventions; the soldier is
            // written as glTF).
            let lowest = |m: &sinew::Model, l: &Legs, p: &[glam::Vec3]| {
                l.feet
                    .iter()
                    .map(|f| p[bone(m, f)].y)
                    .fold(f32::INFINITY, f32::min)
            };
            let rest_t = joints_at(&result, None, 0.0);
            let height = {
                let ys = rest_t.iter().map(|p| p.y);
                ys.clone().fold(f32::MIN, f32::max) - ys.fold(f32::MAX, f32::min)
            };
            let (t0, t1) = source.clips[0].time_range();
            let times: Vec<f32> = (0..=60).map(|k| t0 + (t1 - t0) * k as f32 / 60.0).collect();
            let src_poses: Vec<Vec<glam::Vec3>> = times
                .iter()
                .map(|&t| joints_at(&source, Some(0), t))
                .collect();
            let out_poses: Vec<Vec<glam::Vec3>> = times
                .iter()
                .map(|&t| joints_at(&result, Some(0), t))
                .collect();
            let ratio = leg_length(&result, &lt, &rest_t) / leg_length(&source, &ls, &src_poses[0]);
            let src_floor = planted_floor(&source, &ls);
            let tgt_floor = lowest(&result, &lt, &rest_t);
            let mut worst = 0.0f32;
            for (p, q) in src_poses.iter().zip(&out_poses) {
                let want = (lowest(&source, &ls, p) - src_floor) * ratio;
                let got = lowest(&result, &lt, q) - tgt_floor;
                worst = worst.max((got - want).abs() / height);
            }
            let flat = |v: glam::Vec3| glam::Vec2::new(v.x, v.z);
            let travel = |m: &sinew::Model, l: &Legs, poses: &[Vec<glam::Vec3>]| {
                let h = bone(m, l.hips);
                flat(poses[poses.len() - 1][h] - poses[0][h]).length()
            };
            let (ts, tt) = (
                travel(&source, &ls, &src_poses) * ratio,
                travel(&result, &lt, &out_poses),
            );
            let travel_off = (tt - ts).abs() / ts.max(1e-6);
            report.push(format!(
                "{src_file} -> {tgt_file}: lowest foot off by at most {:.2} % of the height, hips travel {tt:.3} vs the source's scaled {ts:.3} ({:.2} %)",
                100.0 * worst,
                100.0 * travel_off
            ));
            if worst > 0.02 || travel_off > 0.02 {
                failures.push(report.last().unwrap().clone());
            }
        }
    }
    println!("{}", report.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}

fn retarget_options_move_the_root_pin_the_feet_and_set_units() -> Outcome {
    let cmu = harness::shared_file("bvh/cmu_131_02.bvh")?;
    let cesium = harness::shared_file("gltf/CesiumMan/CesiumMan.glb")?;
    let d = temp("options");
    let (s, t) = (cmu.to_str().unwrap(), cesium.to_str().unwrap());
    // Each run: the written model and its report.
    let run = |name: &str, extra: &[&str]| -> (sinew::Model, Value) {
        let (out, report) = (
            d.join(format!("{name}.glb")),
            d.join(format!("{name}.json")),
        );
        let mut args = vec!["retarget", s, t, out.to_str().unwrap(), "--report"];
        args.push(report.to_str().unwrap());
        args.extend_from_slice(extra);
        let (ok, _, err) = sinew(&args);
        assert!(ok, "{name}: {err}");
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        (sinew_formats::load(&out).unwrap(), v)
    };
    let hips_travel = |m: &sinew::Model| {
        let b = m.skeleton.find("Skeleton_torso_joint_1").unwrap();
        let (t0, t1) = m.clips[0].time_range();
        let (a, z) = (joints_at(m, Some(0), t0)[b], joints_at(m, Some(0), t1)[b]);
        glam::Vec2::new(z.x - a.x, z.z - a.z).length()
    };
    let (plain, report) = run("plain", &[]);
    let clip = &report["clips"][0];
    let ratio = clip["root_scale"]["horizontal"].as_f64().unwrap() as f32;
    // The CMU unit (guessed), the pinned feet, each contact's slide.
    let unit = report["unit_meters"]["source"].as_f64().unwrap();
    assert!((unit - 0.0254 / 0.45).abs() < 1e-6, "{report}");
    assert_eq!(clip["foot_lock"], true, "{report}");
    let contacts = clip["contacts"].as_array().unwrap();
    assert!(contacts.len() >= 10, "{report}");
    for c in contacts {
        let (before, after) = (
            c["slide_before"].as_f64().unwrap(),
            c["slide_after"].as_f64().unwrap(),
        );
        assert!(after <= before + 1e-6, "{c}");
        assert!(
            ["left", "right"].contains(&c["foot"].as_str().unwrap()),
            "{c}"
        );
        assert!(
            c["end"].as_f64().unwrap() >= c["start"].as_f64().unwrap(),
            "{c}"
        );
    }
    let travel = hips_travel(&plain);
    assert!(travel > 0.5, "CesiumMan travels {travel} m");
    // --in-place: no travel across the floor.
    let (still, _) = run("in_place", &["--in-place"]);
    let moved = hips_travel(&still);
    assert!(
        moved < 0.01 * travel,
        "in place, the hips travel {moved} of {travel}"
    );
    // --root-scale: twice the leg-length ratio, twice the travel.
    let twice = format!("{}", 2.0 * ratio);
    let (far, report) = run("twice", &["--root-scale", &twice]);
    let far_travel = hips_travel(&far);
    assert!(
        (far_travel / travel - 2.0).abs() < 0.02,
        "--root-scale {twice}: travel {far_travel} against {travel}"
    );
    assert!(
        (report["clips"][0]["root_scale"]["vertical"]
            .as_f64()
            .unwrap() as f32
            - 2.0 * ratio)
            .abs()
            < 1e-5
    );
    // --no-foot-lock: contacts found, feet left alone.
    let (_, report) = run("free", &["--no-foot-lock"]);
    let clip = &report["clips"][0];
    assert_eq!(clip["foot_lock"], false, "{report}");
    assert!(clip["contacts"][0]["slide_after"].is_null(), "{report}");
    // --units: given, not guessed; said by info too; refused for files with their own.
    let (_, report) = run("cm", &["--units", "cm"]);
    assert_eq!(
        report["unit_meters"]["source"].as_f64().unwrap() as f32,
        0.01
    );
    let (ok, out, err) = sinew(&["info", s, "--units", "in", "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["unit_meters"].as_f64().unwrap() as f32, 0.0254, "{out}");
    let (ok, _, err) = sinew(&["info", t, "--units", "cm"]);
    assert!(!ok && err.contains("--units is for BVH files"), "{err}");
    let (ok, _, err) = sinew(&["info", s, "--units", "furlong"]);
    assert!(!ok && err.contains("expected m, cm, mm, in, cmu"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
    Ok(())
}
