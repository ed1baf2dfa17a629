//! Morph targets against three.js's CPU path (`Mesh.getVertexPosition`: morphs, then the
//! bone transform), run by `scripts/three-reference/morph.mjs` under node (`npm ci` there;
//! `.ci/run` does it): AnimatedMorphCube's animated weights, RobotExpressive's face targets
//! with set weights, and a skinned and morphed character that sinew writes itself.

use sinew_reference::harness;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness::{Outcome, Skip};
use serde_json::Value;
use sinew::{Character, Model, Rig};
use sinew_formats::{read_gltf_file, write_glb};

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "animated_morph_cube_matches_three_js",
        animated_morph_cube_matches_three_js,
    ),
    (
        "robot_expressive_face_matches_three_js",
        robot_expressive_face_matches_three_js,
    ),
    (
        "skinned_and_morphed_character_matches_three_js",
        skinned_and_morphed_character_matches_three_js,
    ),
    (
        "morphs_survive_a_glb_round_trip",
        morphs_survive_a_glb_round_trip,
    ),
    (
        "morphs_survive_a_snw_round_trip",
        morphs_survive_a_snw_round_trip,
    ),
];

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `node` with three.js installed, or why not.
fn three() -> Result<PathBuf, Skip> {
    let dir = repo().join("scripts/three-reference");
    if !dir.join("node_modules/three").exists() {
        return Err(Skip(format!(
            "three.js is not installed (run `npm ci` in {})",
            dir.display()
        )));
    }
    match Command::new("node").arg("--version").output() {
        Ok(o) if o.status.success() => Ok(dir.join("morph.mjs")),
        _ => Err(Skip("node is not installed".into())),
    }
}

/// three.js's frames for `file` (clip index or -1, times, weight overrides).
fn reference(script: &Path, file: &Path, clip: i64, times: &[f32], set: &[String]) -> Value {
    let mut c = Command::new("node");
    c.arg(script).arg(file).arg(clip.to_string());
    c.args(times.iter().map(|t| t.to_string()));
    for s in set {
        c.arg("--set").arg(s);
    }
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "three.js: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn size(m: &Model) -> f32 {
    let (mut lo, mut hi) = (glam::Vec3::MAX, glam::Vec3::MIN);
    for p in m.meshes.iter().flat_map(|m| m.positions.iter()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (hi - lo).max_element().max(1e-6)
}

/// Compares one three.js frame with `frame` (weights and every position of every mesh that
/// three.js reports, matched by glTF node, mesh and primitive); returns the meshes compared.
fn compare(model: &Model, frame: &Character, reference: &Value, tol: f32, what: &str) -> usize {
    let mut compared = 0;
    for r in reference["meshes"].as_array().unwrap() {
        let key = [
            r["node"].as_u64().unwrap() as usize,
            r["mesh"].as_u64().unwrap() as usize,
            r["primitive"].as_u64().unwrap() as usize,
        ];
        let Some(i) = model.meshes.iter().position(|m| m.source == Some(key)) else {
            panic!("{what}: three.js mesh {key:?} not in sinew's model");
        };
        let weights: Vec<f32> = r["weights"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_f64().unwrap() as f32)
            .collect();
        assert_eq!(
            weights.len(),
            frame.morph_weights[i].len(),
            "{what} {key:?}"
        );
        for (a, b) in weights.iter().zip(&frame.morph_weights[i]) {
            assert!(
                (a - b).abs() <= 1e-5,
                "{what} {key:?}: weight {b} vs three.js {a}"
            );
        }
        let pos = r["positions"].as_array().unwrap();
        let ours = &frame.skinned[i].positions;
        assert_eq!(pos.len(), 3 * ours.len(), "{what} {key:?}");
        for (v, p) in ours.iter().enumerate() {
            for k in 0..3 {
                let t = pos[3 * v + k].as_f64().unwrap() as f32;
                assert!(
                    (p[k] - t).abs() <= tol,
                    "{what} {key:?} vertex {v}: {p} vs three.js component {k} = {t}"
                );
            }
        }
        compared += 1;
    }
    compared
}

fn animated_morph_cube_matches_three_js() -> Outcome {
    let script = three()?;
    let file = harness::shared_file("gltf/AnimatedMorphCube/AnimatedMorphCube.glb")?;
    let model = read_gltf_file(&file).unwrap();
    assert_eq!(model.meshes[0].morph_targets.len(), 2);
    assert_eq!(model.clips[0].morph.len(), 1);
    let times = [0.0, 0.37, 1.0, 1.61, 2.2, 2.93, 3.5, 4.19, 5.0];
    let r = reference(&script, &file, 0, &times, &[]);
    let rig = Rig::build(&model).unwrap();
    let mut frame = Character::new(&rig);
    let tol = 1e-5 * size(&model);
    let mut moved = 0.0f32;
    for (t, rf) in times.iter().zip(r["frames"].as_array().unwrap()) {
        frame.evaluate(&rig, Some(0), *t, false).unwrap();
        assert_eq!(compare(&model, &frame, rf, tol, &format!("t={t}")), 1);
        moved = moved.max(
            frame.morph_weights[0]
                .iter()
                .fold(0.0, |a, w| a.max(w.abs())),
        );
    }
    // The clip really drives the shape (not a comparison of two rest poses).
    assert!(moved > 0.5, "largest weight {moved}");
    Ok(())
}

fn robot_expressive_face_matches_three_js() -> Outcome {
    let script = three()?;
    let file = harness::shared_file("gltf/RobotExpressive/RobotExpressive.glb")?;
    let model = read_gltf_file(&file).unwrap();
    let head: Vec<usize> = (0..model.meshes.len())
        .filter(|i| !model.meshes[*i].morph_targets.is_empty())
        .collect();
    assert_eq!(
        head.len(),
        3,
        "the head's three primitives carry the face targets"
    );
    let names: Vec<&str> = model.meshes[head[0]]
        .morph_targets
        .iter()
        .map(|t| t.name.as_str())
        .collect();
    assert_eq!(names, ["Angry", "Surprised", "Sad"]);
    let node = model.meshes[head[0]].source.unwrap()[0];
    let rig = Rig::build(&model).unwrap();
    let mut frame = Character::new(&rig);
    let tol = 1e-5 * size(&model);
    for (clip, t, w) in [
        (2usize, 0.5f32, [1.0f32, 0.0, 0.0]),
        (10, 0.3, [0.2, 0.7, 0.45]),
        (5, 1.0, [0.0, 0.0, 1.0]),
    ] {
        let set = format!("{node}={},{},{}", w[0], w[1], w[2]);
        let r = reference(&script, &file, clip as i64, &[t], &[set]);
        frame.pose(&rig, Some(clip), t).unwrap();
        for i in &head {
            frame.morph_weights[*i].copy_from_slice(&w);
        }
        frame.skin(&rig, false).unwrap();
        let n = compare(
            &model,
            &frame,
            &r["frames"][0],
            tol,
            &format!("clip {clip} t={t}"),
        );
        assert_eq!(n, r["frames"][0]["meshes"].as_array().unwrap().len());
    }
    Ok(())
}

/// The demo character with two morph targets on its skinned mesh and default weights, as
/// sinew writes it.
fn morphed_demo() -> Model {
    let mut m = sinew_offline::demo::build();
    let mesh = &mut m.meshes[0];
    let n = mesh.vertex_count();
    let top = mesh.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let inflate: Vec<glam::Vec3> = (0..n)
        .map(|v| {
            let p = mesh.positions[v];
            if p.y > 0.5 * top {
                mesh.normals[v] * 0.04
            } else {
                glam::Vec3::ZERO
            }
        })
        .collect();
    let lean: Vec<glam::Vec3> = (0..n)
        .map(|v| glam::Vec3::new(0.03 * mesh.positions[v].y, 0.0, 0.01 * (v % 7) as f32))
        .collect();
    mesh.morph_targets = vec![
        sinew::morph::MorphTarget {
            name: "inflate".into(),
            positions: inflate.into(),
            ..Default::default()
        },
        sinew::morph::MorphTarget {
            name: "lean".into(),
            positions: lean.into(),
            ..Default::default()
        },
    ];
    mesh.morph_weights = vec![0.8, -0.35];
    sinew_formats::convert::to_right_handed(&m)
}

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("sinew-morph-{name}-{}.glb", std::process::id()))
}

fn skinned_and_morphed_character_matches_three_js() -> Outcome {
    let script = three()?;
    let model = morphed_demo();
    let mut warnings = Vec::new();
    let bytes = write_glb(&model, &mut warnings).unwrap();
    let file = temp("demo");
    std::fs::write(&file, bytes).unwrap();
    let read = read_gltf_file(&file).unwrap();
    let clip = read.find_clip("walk").unwrap();
    let times = [0.0, 0.21, 0.55, 0.9];
    let r = reference(&script, &file, clip as i64, &times, &[]);
    let rig = Rig::build(&read).unwrap();
    let mut frame = Character::new(&rig);
    let tol = 1e-5 * size(&read);
    let mut moved = 0.0f32;
    for (t, rf) in times.iter().zip(r["frames"].as_array().unwrap()) {
        frame.evaluate(&rig, Some(clip), *t, false).unwrap();
        // One primitive per material subset of the demo's mesh.
        assert_eq!(compare(&read, &frame, rf, tol, &format!("t={t}")), 3);
        // The morph moved the skinned vertices: sinew without it differs from three.js.
        let mut plain = Character::new(&rig);
        plain.pose(&rig, Some(clip), *t).unwrap();
        plain
            .morph_weights
            .iter_mut()
            .flatten()
            .for_each(|w| *w = 0.0);
        plain.skin(&rig, false).unwrap();
        for (pa, pb) in plain.skinned.iter().zip(&frame.skinned) {
            for (a, b) in pa.positions.iter().zip(&pb.positions) {
                moved = moved.max((*a - *b).length());
            }
        }
    }
    assert!(moved > 0.02, "the morph moved vertices by at most {moved}");
    let _ = std::fs::remove_file(&file);
    Ok(())
}

/// Adds the shared assets with morph targets to `models`; the skip names any that are
/// missing (the tests run on what is there, then show as ignored).
fn add_shared_morph_models(models: &mut Vec<(String, Model)>) -> Option<Skip> {
    let mut missing = None;
    for rel in [
        "gltf/AnimatedMorphCube/AnimatedMorphCube.glb",
        "gltf/RobotExpressive/RobotExpressive.glb",
    ] {
        match harness::shared_file(rel) {
            Ok(p) => models.push((rel.into(), read_gltf_file(&p).unwrap())),
            Err(s) => missing = Some(s),
        }
    }
    missing
}

fn morphs_survive_a_glb_round_trip() -> Outcome {
    let demo = write_glb(&morphed_demo(), &mut Vec::new()).unwrap();
    let demo = sinew_formats::read_gltf("demo.glb", &demo, None).unwrap();
    let mut models = vec![("demo".to_string(), demo)];
    let missing = add_shared_morph_models(&mut models);
    for (name, m) in &models {
        let bytes = write_glb(m, &mut Vec::new()).unwrap();
        let back = sinew_formats::read_gltf(name, &bytes, None).unwrap();
        let with: Vec<_> = m
            .meshes
            .iter()
            .filter(|x| !x.morph_targets.is_empty())
            .collect();
        let back_with: Vec<_> = back
            .meshes
            .iter()
            .filter(|x| !x.morph_targets.is_empty())
            .collect();
        assert_eq!(with.len(), back_with.len(), "{name}");
        for (a, b) in with.iter().zip(&back_with) {
            assert_eq!(a.morph_targets, b.morph_targets, "{name} mesh {}", a.name);
            let mut wa = a.morph_weights.clone();
            wa.resize(a.morph_targets.len(), 0.0);
            assert_eq!(wa, b.morph_weights, "{name} mesh {}", a.name);
        }
        for (ca, cb) in m.clips.iter().zip(&back.clips) {
            assert_eq!(ca.morph.len(), cb.morph.len(), "{name} clip {}", ca.name);
            for (x, y) in ca.morph.iter().zip(&cb.morph) {
                assert_eq!(
                    (&x.times, &x.values, x.interpolation, x.targets),
                    (&y.times, &y.values, y.interpolation, y.targets)
                );
            }
        }
    }
    missing.map_or(Ok(()), Err)
}

fn morphs_survive_a_snw_round_trip() -> Outcome {
    let mut models = vec![("demo".to_string(), morphed_demo())];
    let missing = add_shared_morph_models(&mut models);
    for (name, m) in &models {
        let clips: Vec<_> = (0..m.clips.len())
            .map(|i| {
                sinew_offline::compress::compress(
                    m,
                    i,
                    &sinew_offline::compress::Settings::default(),
                )
                .unwrap()
                .0
            })
            .collect();
        let bytes = sinew_formats::write_snw(m, &clips).unwrap();
        let snw = sinew_formats::read_snw(name, &bytes).unwrap();
        for (a, b) in m.meshes.iter().zip(&snw.model.meshes) {
            assert_eq!(a.morph_targets, b.morph_targets, "{name} {}", a.name);
            assert_eq!(a.morph_weights, b.morph_weights, "{name} {}", a.name);
        }
        for (a, b) in m.clips.iter().zip(&snw.clips) {
            assert_eq!(a.morph, b.morph, "{name} clip {}", a.name);
        }
        // Written again from what was read: the same bytes.
        assert_eq!(
            sinew_formats::write_snw(&snw.model, &snw.clips).unwrap(),
            bytes,
            "{name}"
        );
        // Played from the file, the weights are the clip's.
        let played = snw.model_with_clips();
        let rig = Rig::with_compressed(&played, snw.clips.clone()).unwrap();
        let raw = Rig::build(m).unwrap();
        let (mut fa, mut fb) = (Character::new(&raw), Character::new(&rig));
        for c in 0..m.clips.len() {
            let (t0, t1) = m.clips[c].time_range();
            for k in [0.1f32, 0.5, 0.9] {
                let t = t0 + k * (t1 - t0);
                fa.pose(&raw, Some(c), t).unwrap();
                fb.pose(&rig, Some(c), t).unwrap();
                assert_eq!(fa.morph_weights, fb.morph_weights, "{name} clip {c} t={t}");
            }
        }
    }
    missing.map_or(Ok(()), Err)
}
