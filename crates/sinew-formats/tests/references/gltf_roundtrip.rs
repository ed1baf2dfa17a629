//! Round trips through GLB export: glTF → sinew → glb → sinew, M3D → glb → M3D, glTF → M3D.

use sinew_reference::harness;

use harness::Outcome;

/// The tests of this module, by name.
pub const TESTS: &[harness::Test] = &[
    (
        "gltf_through_glb_gives_the_same_results",
        gltf_through_glb_gives_the_same_results,
    ),
    ("soldier_m3d_to_glb_to_m3d", soldier_m3d_to_glb_to_m3d),
    ("demo_m3d_to_glb_to_m3d", demo_m3d_to_glb_to_m3d),
    (
        "gltf_to_m3d_keeps_the_animation",
        gltf_to_m3d_keeps_the_animation,
    ),
    (
        "a_node_with_skinned_and_rigid_primitives_exports",
        a_node_with_skinned_and_rigid_primitives_exports,
    ),
];

use glam::{Mat4, Vec3};
use sinew::{Character, Model};
use sinew_formats::convert::{prepare_for_m3d, to_right_handed};
use sinew_formats::{read_gltf, read_gltf_file, read_m3d, read_m3d_file, write_glb, write_m3d};
use sinew_offline::demo;

const ASSETS: [&str; 11] = [
    "RiggedSimple/RiggedSimple.glb",
    "RiggedFigure/RiggedFigure.glb",
    "SimpleSkin/glTF/SimpleSkin.gltf",
    "CesiumMan/CesiumMan.glb",
    "BrainStem/BrainStem.glb",
    "Fox/Fox.glb",
    "RecursiveSkeletons/RecursiveSkeletons.glb",
    "RobotExpressive/RobotExpressive.glb",
    "InterpolationTest/InterpolationTest.glb",
    "AssetGenerator_Animation_Skin/Animation_Skin_06.gltf",
    "AssetGenerator_Animation_Skin/Animation_Skin_08.gltf",
];

fn size(m: &Model) -> f32 {
    let (lo, hi) = m
        .meshes
        .iter()
        .flat_map(|m| &m.positions)
        .fold((Vec3::MAX, Vec3::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
    (hi - lo).max_element().max(1e-6)
}

fn times(m: &Model, clip: usize) -> Vec<f32> {
    let (s, e) = m.clips[clip].time_range();
    (0..=8)
        .map(|k| s - 0.1 + (e - s + 0.3) * k as f32 / 8.0)
        .collect()
}

/// Model-space skinned positions of all meshes, concatenated (mesh space mapped by its node).
fn model_space(m: &Model, f: &Character) -> Vec<Vec3> {
    m.meshes
        .iter()
        .zip(&f.skinned)
        .flat_map(|(mesh, s)| {
            let to_model = mesh.node.map_or(Mat4::IDENTITY, |n| f.to_root[n]);
            s.positions
                .iter()
                .map(move |p| to_model.transform_point3(*p))
        })
        .collect()
}

fn glb(m: &Model) -> Vec<u8> {
    let mut warnings = Vec::new();
    let bytes = write_glb(m, &mut warnings).unwrap();
    // The gltf crate parses and validates the JSON (indices, types, required fields).
    gltf::Gltf::from_slice(&bytes)
        .unwrap_or_else(|e| panic!("exported GLB does not validate: {e:?}"));
    bytes
}

fn gltf_through_glb_gives_the_same_results() -> Outcome {
    for rel in ASSETS {
        let p = harness::shared_file(&format!("gltf/{rel}"))?;
        let a = read_gltf_file(&p).unwrap();
        let b = read_gltf("exported.glb", &glb(&a), None).unwrap();
        assert_eq!(a.meshes.len(), b.meshes.len(), "{rel}");
        assert_eq!(a.skeleton.parents, b.skeleton.parents, "{rel}");
        assert_eq!(a.clips.len(), b.clips.len(), "{rel}");
        let tol = 1e-6 * size(&a);
        let fa_rig = sinew::Rig::build(&a).unwrap();
        let fb_rig = sinew::Rig::build(&b).unwrap();
        let (mut fa, mut fb) = (Character::new(&fa_rig), Character::new(&fb_rig));
        let clips: Vec<Option<usize>> = std::iter::once(None)
            .chain((0..a.clips.len()).map(Some))
            .collect();
        for c in clips {
            for t in c.map_or(vec![0.0], |c| times(&a, c)) {
                fa.evaluate(&fa_rig, c, t, true).unwrap();
                fb.evaluate(&fb_rig, c, t, true).unwrap();
                for (x, y) in fa.skinned.iter().zip(&fb.skinned) {
                    for (p, q) in x.positions.iter().zip(&y.positions) {
                        assert!(
                            (*p - *q).abs().max_element() <= tol,
                            "{rel} clip {c:?} t={t}: {p} vs {q}"
                        );
                    }
                }
            }
        }
    }
    Ok(())
}

fn facing_fraction(m: &Model) -> f64 {
    let (mut along, mut n) = (0usize, 0usize);
    for mesh in m.meshes.iter().filter(|m| !m.normals.is_empty()) {
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.positions[i as usize]);
            let nrm = mesh.normals[t[0] as usize]
                + mesh.normals[t[1] as usize]
                + mesh.normals[t[2] as usize];
            along += ((b - a).cross(c - a).dot(nrm) > 0.0) as usize;
            n += 1;
        }
    }
    if n == 0 { 1.0 } else { along as f64 / n as f64 }
}

/// `p` turned 180° about +Y, as conversions between the M3D and glTF conventions turn
/// models (M3D characters face −Z, glTF ones +Z).
fn half(p: Vec3) -> Vec3 {
    Vec3::new(-p.x, p.y, -p.z)
}

fn soldier_like_round_trip(m: &Model, what: &str) {
    // M3D → glTF: triangles must face along their normals (counter-clockwise front faces).
    let right = to_right_handed(m);
    assert!(facing_fraction(m) < 0.01, "{what}: M3D winding");
    assert!(facing_fraction(&right) > 0.99, "{what}: converted winding");
    let g = read_gltf("exported.glb", &glb(&right), None).unwrap();
    let (back, notes) = prepare_for_m3d(&g).unwrap();
    let back = read_m3d("back.m3d", write_m3d(&back).unwrap().as_bytes()).unwrap();
    assert_eq!(
        back.skeleton.parents, m.skeleton.parents,
        "{what}: {notes:?}"
    );
    assert_eq!(
        back.meshes[0].indices, m.meshes[0].indices,
        "{what}: winding restored"
    );
    assert_eq!(back.meshes[0].subsets.len(), m.meshes[0].subsets.len());
    let tol = 1e-6 * size(m);
    let f0_rig = sinew::Rig::build(m).unwrap();
    let f1_rig = sinew::Rig::build(&g).unwrap();
    let f2_rig = sinew::Rig::build(&back).unwrap();
    let (mut f0, mut f1, mut f2) = (
        Character::new(&f0_rig),
        Character::new(&f1_rig),
        Character::new(&f2_rig),
    );
    for c in 0..m.clips.len() {
        for t in times(m, c) {
            f0.evaluate(&f0_rig, Some(c), t, true).unwrap();
            f1.evaluate(&f1_rig, Some(c), t, true).unwrap();
            f2.evaluate(&f2_rig, Some(c), t, true).unwrap();
            let (p0, p1, p2) = (
                model_space(m, &f0),
                model_space(&g, &f1),
                model_space(&back, &f2),
            );
            for v in 0..p0.len() {
                // glTF's copy is turned to face +Z; the M3D one back (see `convert`).
                assert!(
                    (half(p0[v]) - p1[v]).abs().max_element() <= tol,
                    "{what} glb t={t} v{v}: {} vs {}",
                    half(p0[v]),
                    p1[v]
                );
                assert!(
                    (p0[v] - p2[v]).abs().max_element() <= tol,
                    "{what} m3d t={t} v{v}: {} vs {}",
                    p0[v],
                    p2[v]
                );
            }
        }
    }
}

fn soldier_m3d_to_glb_to_m3d() -> Outcome {
    let p = harness::shared_file("soldier/soldier.m3d")?;
    soldier_like_round_trip(&read_m3d_file(&p).unwrap(), "soldier");
    Ok(())
}

fn demo_m3d_to_glb_to_m3d() -> Outcome {
    soldier_like_round_trip(&demo::build(), "demo");
    Ok(())
}

fn gltf_to_m3d_keeps_the_animation() -> Outcome {
    for rel in ASSETS.iter().filter(|r| !r.contains("Interpolation")) {
        let p = harness::shared_file(&format!("gltf/{rel}"))?;
        let g = read_gltf_file(&p).unwrap();
        let (m, notes) = prepare_for_m3d(&g).unwrap();
        let m = read_m3d("converted.m3d", write_m3d(&m).unwrap().as_bytes()).unwrap();
        // glTF assets face along their normals; the M3D conversion turns them to M3D's winding.
        assert!(facing_fraction(&g) > 0.9, "{rel}: {}", facing_fraction(&g));
        // Computed normals (where the file has none) face the way M3D's winding does too.
        assert!(facing_fraction(&m) < 0.1, "{rel}: {}", facing_fraction(&m));
        let fg_rig = sinew::Rig::build(&g).unwrap();
        let fm_rig = sinew::Rig::build(&m).unwrap();
        let (mut fg, mut fm) = (Character::new(&fg_rig), Character::new(&fm_rig));
        fg.evaluate(&fg_rig, None, 0.0, false).unwrap();
        let rest = model_space(&g, &fg);
        let (lo, hi) = rest
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
        let tol = 1e-5 * (hi - lo).max_element();
        for c in 0..g.clips.len() {
            for t in times(&g, c) {
                fg.evaluate(&fg_rig, Some(c), t, false).unwrap();
                fm.evaluate(&fm_rig, Some(c), t, false).unwrap();
                let (a, b) = (model_space(&g, &fg), model_space(&m, &fm));
                assert_eq!(a.len(), b.len(), "{rel}: {notes:?}");
                let worst = a
                    .iter()
                    .zip(&b)
                    .map(|(x, y)| (half(*x) - *y).abs().max_element())
                    .fold(0.0, f32::max);
                assert!(
                    worst <= tol,
                    "{rel} clip {c} t={t}: off by {worst} (tolerance {tol}); notes {notes:?}"
                );
            }
        }
    }
    Ok(())
}

fn a_node_with_skinned_and_rigid_primitives_exports() -> Outcome {
    // Found by fuzzing: primitives of one node, one with JOINTS_0 and one without.
    let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/tiny.glb")).unwrap();
    let mut m = read_gltf("tiny.glb", &bytes, None).unwrap();
    assert_eq!(m.meshes[0].node, m.meshes[1].node);
    m.meshes[1].joints.clear();
    m.meshes[1].weights.clear();
    m.meshes[1].skin = None;
    m.validate().unwrap();
    let back = read_gltf("mixed.glb", &glb(&m), None).unwrap();
    let fa_rig = sinew::Rig::build(&m).unwrap();
    let fb_rig = sinew::Rig::build(&back).unwrap();
    let (mut fa, mut fb) = (Character::new(&fa_rig), Character::new(&fb_rig));
    fa.evaluate(&fa_rig, Some(0), 0.5, false).unwrap();
    fb.evaluate(&fb_rig, Some(0), 0.5, false).unwrap();
    assert_eq!(model_space(&m, &fa), model_space(&back, &fb));
    Ok(())
}
