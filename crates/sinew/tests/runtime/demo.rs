//! The built-in character: size, weights, geometry conventions, and that it animates.

use glam::Vec3;
use sinew::Character;
use sinew_offline::demo;

#[test]
fn demo_meets_the_brief() {
    let m = demo::build();
    m.validate().unwrap();
    assert!(m.skeleton.len() >= 20);
    assert!(m.clips.len() >= 2);
    assert!(m.vertex_count() >= 5000);
    assert!(m.materials.len() >= 2);
    assert_eq!(m.meshes[0].subsets.len(), m.materials.len());
    let mesh = &m.meshes[0];
    let mut counts = [0usize; 5];
    for (w, n) in mesh.weights.iter().zip(&mesh.normals) {
        let nonzero = w.iter().filter(|x| **x > 0.0).count();
        counts[nonzero] += 1;
        assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-5, "{w:?}");
        assert!(
            w.windows(2).all(|p| p[0] >= p[1]),
            "weights sorted descending: {w:?}"
        );
        assert!((n.length() - 1.0).abs() < 1e-4);
    }
    assert_eq!(counts[0], 0);
    assert!(
        counts[1] > 0 && counts[2] > 0 && counts[3] > 0,
        "influence histogram {counts:?}"
    );
    for (t, n) in mesh.tangents.iter().zip(&mesh.normals) {
        assert!(t.truncate().dot(*n).abs() < 1e-3 && t.w.abs() == 1.0);
    }
}

#[test]
fn demo_is_a_standing_figure_wound_like_the_soldier() {
    let m = demo::build();
    let mesh = &m.meshes[0];
    let (lo, hi) = mesh
        .positions
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
    let size = hi - lo;
    assert!((1.6..2.0).contains(&size.y), "height {size}");
    assert!(
        size.x < size.y && size.z < 0.5 * size.y,
        "proportions {size}"
    );
    assert!(lo.y > -0.05 && lo.y < 0.05, "feet on the ground: {lo}");
    // soldier.m3d winding: cross(v1 - v0, v2 - v0) points against the vertex normals.
    let mut against = 0;
    let tris = mesh.indices.chunks_exact(3);
    let n = tris.len();
    for t in tris {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.positions[i as usize]);
        let nrm =
            mesh.normals[t[0] as usize] + mesh.normals[t[1] as usize] + mesh.normals[t[2] as usize];
        if (b - a).cross(c - a).dot(nrm) < 0.0 {
            against += 1;
        }
    }
    assert!(against as f64 > 0.99 * n as f64, "{against} of {n}");
}

#[test]
fn demo_clips_move_the_mesh_and_stay_finite() {
    let m = demo::build();
    let f_rig = sinew::Rig::build(&m).unwrap();
    let mut f = Character::new(&f_rig);
    for (c, clip) in m.clips.iter().enumerate() {
        let mut previous: Option<Vec<Vec3>> = None;
        for i in 0..8 {
            let t = clip.start_time() + clip.duration() * (i as f32 + 0.37) / 8.0;
            f.evaluate(&f_rig, Some(c), t, true).unwrap();
            let p = f.skinned[0].positions.clone();
            assert!(p.iter().all(|v| v.is_finite()));
            if let Some(q) = previous {
                let moved = p
                    .iter()
                    .zip(&q)
                    .map(|(a, b)| a.distance(*b))
                    .fold(0f32, f32::max);
                assert!(
                    moved > 0.01,
                    "clip {} barely moves between frames ({moved})",
                    clip.name
                );
            }
            previous = Some(p);
        }
        // Looping clips start and end in the same pose.
        f.evaluate(&f_rig, Some(c), clip.start_time(), false)
            .unwrap();
        let a = f.skinned[0].positions.clone();
        f.evaluate(&f_rig, Some(c), clip.end_time(), false).unwrap();
        let d = a
            .iter()
            .zip(&f.skinned[0].positions)
            .map(|(x, y)| x.distance(*y))
            .fold(0f32, f32::max);
        assert!(d < 1e-4, "{} does not loop: {d}", clip.name);
    }
    // Rest pose: skinning matrices are the identity, vertices stay in the bind pose.
    f.evaluate(&f_rig, None, 0.0, false).unwrap();
    let d = f.skinned[0]
        .positions
        .iter()
        .zip(&m.meshes[0].positions)
        .map(|(a, b)| a.distance(*b))
        .fold(0f32, f32::max);
    assert!(d < 1e-5, "{d}");
}

#[test]
fn bone_model_gives_a_bone_by_name_in_model_space() {
    // At rest, the demo's joints sit where its table places them (authored facing +Z and
    // turned 180° about +Y to face −Z, as M3D characters do: x and z negated).
    let m = sinew_offline::demo::build();
    let rig = sinew::Rig::build(&m).unwrap();
    let mut f = sinew::Character::new(&rig);
    f.pose(&rig, None, 0.0).unwrap();
    for (name, at) in [
        ("hips", glam::Vec3::new(0.0, 1.0, 0.0)),
        ("hand_l", glam::Vec3::new(-0.45, 0.97, -0.02)),
        ("toe_r", glam::Vec3::new(0.1, 0.03, -0.13)),
    ] {
        let p = f.bone_model(&rig, name).unwrap().w_axis.truncate();
        assert!((p - at).length() < 1e-5, "{name}: {p} vs {at}");
    }
    assert_eq!(f.bone_model(&rig, "tail"), None);
    // Posed, it is the frame's to-root matrix of that bone.
    f.pose(&rig, Some(0), 0.3).unwrap();
    let b = m.skeleton.find("forearm_r").unwrap();
    assert_eq!(f.bone_model(&rig, "forearm_r"), Some(f.to_root[b]));
}
