//! Up to 8 influences per vertex (glTF JOINTS_1/WEIGHTS_1): skinned on all 8, kept through
//! GLB export and import, reduced to the 4 largest (with a note) for M3D.

use glam::{DVec3, Mat4, Quat, Vec2, Vec3, Vec4};
use sinew::{
    Channel, Character, Clip, Handedness, Material, Mesh, Model, Skeleton, Skin, Subset, Track,
    Transform,
};
use sinew_formats::convert::prepare_for_m3d;
use sinew_formats::{read_gltf, write_glb};

fn model() -> Model {
    let n = 9;
    let parents: Vec<Option<usize>> = (0..n)
        .map(|i| if i == 0 { None } else { Some(i - 1) })
        .collect();
    let rest: Vec<Transform> = (0..n)
        .map(|i| Transform {
            translation: if i == 0 { Vec3::ZERO } else { Vec3::Y },
            ..Transform::IDENTITY
        })
        .collect();
    let inverse_binds: Vec<Mat4> = (0..n)
        .map(|i| Mat4::from_translation(Vec3::new(0.0, -(i as f32), 0.0)))
        .collect();
    let mut mesh = Mesh {
        name: "strip".into(),
        skin: Some(0),
        ..Mesh::default()
    };
    for v in 0..24u32 {
        let y = v as f32 * 8.0 / 23.0;
        mesh.positions.push(Vec3::new((v % 2) as f32 * 0.3, y, 0.0));
        mesh.normals.push(Vec3::Z);
        mesh.tangents.push(Vec4::new(1.0, 0.0, 0.0, 1.0));
        mesh.uvs.push(Vec2::new(0.0, y / 8.0));
        // 8 distinct joints, weights 8:7:...:1 rotated by the vertex number, sum 1.
        let j: Vec<u16> = (0..8).map(|k| ((v as usize + k) % n) as u16).collect();
        let w: Vec<f32> = (0..8).map(|k| (8 - k) as f32 / 36.0).collect();
        mesh.joints.push([j[0], j[1], j[2], j[3]]);
        mesh.extra_joints.push([j[4], j[5], j[6], j[7]]);
        mesh.weights.push([w[0], w[1], w[2], w[3]]);
        mesh.extra_weights.push([w[4], w[5], w[6], w[7]]);
    }
    for v in (0..22u32).step_by(2) {
        mesh.indices
            .extend_from_slice(&[v, v + 2, v + 1, v + 1, v + 2, v + 3]);
    }
    mesh.subsets = vec![Subset {
        id: 0,
        vertex_start: 0,
        vertex_count: 24,
        face_start: 0,
        face_count: mesh.triangle_count() as u32,
        material: 0,
    }];
    let times = vec![0.0, 1.0];
    let tracks = (0..n)
        .map(|i| Track {
            rotation: Channel::linear(
                times.clone(),
                vec![Quat::IDENTITY, Quat::from_rotation_z(0.15 * i as f32)],
            ),
            ..Track::default()
        })
        .collect();
    Model {
        handedness: Handedness::Right,
        skeleton: Skeleton::new((0..n).map(|i| format!("j{i}")).collect(), parents, rest).unwrap(),
        skins: vec![Skin {
            name: "s".into(),
            joints: (0..n).collect(),
            inverse_binds,
        }],
        meshes: vec![mesh],
        materials: vec![Material::default()],
        clips: vec![Clip {
            frame_rate: None,
            morph: Vec::new(),
            name: "bend".into(),
            tracks,
        }],
        ..Model::default()
    }
}

fn expected(m: &Model, f: &Character, v: usize) -> DVec3 {
    let mesh = &m.meshes[0];
    let js = mesh.joints[v].iter().chain(&mesh.extra_joints[v]);
    let ws = mesh.weights[v].iter().chain(&mesh.extra_weights[v]);
    js.zip(ws)
        .map(|(j, w)| {
            f.palettes[0][*j as usize]
                .as_dmat4()
                .transform_point3(mesh.positions[v].as_dvec3())
                * *w as f64
        })
        .sum()
}

#[test]
fn all_eight_influences_are_blended_and_kept() {
    let m = model();
    m.validate().unwrap();
    let f_rig = sinew::Rig::build(&m).unwrap();
    let mut f = Character::new(&f_rig);
    f.evaluate(&f_rig, Some(0), 0.7, false).unwrap();
    for v in 0..24 {
        assert!(
            (f.skinned[0].positions[v].as_dvec3() - expected(&m, &f, v))
                .abs()
                .max_element()
                < 1e-5
        );
    }
    // Dropping the last 4 would move vertices: the test would notice.
    let mut four = m.clone();
    four.meshes[0].extra_joints.clear();
    four.meshes[0].extra_weights.clear();
    let f4_rig = sinew::Rig::build(&four).unwrap();
    let mut f4 = Character::new(&f4_rig);
    f4.evaluate(&f4_rig, Some(0), 0.7, false).unwrap();
    let moved = f4.skinned[0]
        .positions
        .iter()
        .zip(&f.skinned[0].positions)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f32::max);
    assert!(moved > 0.01, "{moved}");

    let mut warnings = Vec::new();
    let back = read_gltf("eight.glb", &write_glb(&m, &mut warnings).unwrap(), None).unwrap();
    assert_eq!(back.meshes[0].extra_joints, m.meshes[0].extra_joints);
    assert_eq!(back.meshes[0].extra_weights, m.meshes[0].extra_weights);
    let fb_rig = sinew::Rig::build(&back).unwrap();
    let mut fb = Character::new(&fb_rig);
    fb.evaluate(&fb_rig, Some(0), 0.7, false).unwrap();
    assert_eq!(fb.skinned[0].positions, f.skinned[0].positions);

    let (m3d, notes) = prepare_for_m3d(&m).unwrap();
    assert!(
        notes.iter().any(|n| n.contains("more than 4 influences")),
        "{notes:?}"
    );
    assert!(
        m3d.meshes
            .iter()
            .flat_map(|mesh| mesh.weights.iter())
            .all(|w| (w.iter().sum::<f32>() - 1.0).abs() < 1e-6)
    );
}
