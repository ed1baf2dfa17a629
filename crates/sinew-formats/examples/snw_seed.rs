//! Writes a tiny `.snw` (3 bones, one skinned quad with two morph targets, a material, an
//! image, two clips, one with a morph-weight channel) to the path given: the fuzz target's
//! seed (`fuzz/seeds/tiny.snw`).

use glam::{Mat4, Quat, Vec2, Vec3};
use sinew::skeleton::SkeletonBuilder;
use sinew::{Channel, Clip, Image, Material, Mesh, Model, Skin, Track, Transform};
use sinew_offline::compress::{Settings, compress};

fn main() {
    let path = std::env::args().nth(1).expect("usage: snw_seed OUT.snw");
    let mut b = SkeletonBuilder::new();
    let t = |y: f32| Transform {
        translation: Vec3::new(0.0, y, 0.0),
        ..Transform::IDENTITY
    };
    let root = b.add("root", None, t(0.0));
    let mid = b.add("mid", Some(root), t(1.0));
    b.add("tip", Some(mid), t(1.0));
    let (skeleton, _) = b.build().unwrap();
    let ts: Vec<f32> = (0..40).map(|i| i as f32 / 30.0).collect();
    let bend = Track {
        rotation: Channel::linear(
            ts.clone(),
            ts.iter().map(|t| Quat::from_rotation_z(t.sin())).collect(),
        ),
        ..Default::default()
    };
    let walk = Track {
        translation: Channel::linear(
            ts.clone(),
            ts.iter().map(|t| Vec3::new(*t, 0.0, 0.0)).collect(),
        ),
        ..Default::default()
    };
    let mesh = Mesh {
        name: "quad".into(),
        skin: Some(0),
        positions: vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ]
        .into(),
        normals: vec![Vec3::Z; 4].into(),
        uvs: vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y].into(),
        joints: vec![[0, 1, 0, 0], [0, 1, 0, 0], [1, 2, 0, 0], [2, 0, 0, 0]].into(),
        weights: vec![
            [1.0, 0.0, 0.0, 0.0],
            [0.5, 0.5, 0.0, 0.0],
            [0.5, 0.5, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0],
        ]
        .into(),
        indices: vec![0, 1, 2, 0, 2, 3].into(),
        node: Some(0),
        morph_targets: vec![
            sinew::morph::MorphTarget {
                name: "up".into(),
                positions: vec![Vec3::Y; 4].into(),
                normals: vec![Vec3::X * 0.1; 4].into(),
                ..Default::default()
            },
            sinew::morph::MorphTarget {
                name: "out".into(),
                positions: vec![Vec3::Z, Vec3::ZERO, Vec3::ZERO, Vec3::Z].into(),
                ..Default::default()
            },
        ],
        morph_weights: vec![0.5, 0.0],
        ..Default::default()
    };
    let mut model = Model {
        skeleton,
        skins: vec![Skin {
            name: "skin".into(),
            joints: vec![0, 1, 2],
            inverse_binds: vec![
                Mat4::IDENTITY,
                Mat4::from_translation(-Vec3::Y),
                Mat4::from_translation(-2.0 * Vec3::Y),
            ],
        }],
        meshes: vec![mesh],
        materials: vec![Material {
            diffuse_map: Some("tex.png".into()),
            ..Default::default()
        }],
        images: vec![Image {
            name: "tex.png".into(),
            mime: "image/png".into(),
            bytes: vec![0x89, b'P', b'N', b'G'],
        }],
        clips: vec![
            Clip {
                frame_rate: None,
                morph: vec![sinew::morph::MorphChannel {
                    node: 0,
                    targets: 2,
                    interpolation: sinew::Interpolation::CubicSpline,
                    times: vec![0.0, 0.5, 1.0],
                    values: vec![
                        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                        0.0, 0.0, 0.0,
                    ],
                }],
                name: "bend".into(),
                tracks: vec![Track::default(), bend, Track::default()],
            },
            Clip {
                frame_rate: None,
                morph: Vec::new(),
                name: "walk".into(),
                tracks: vec![walk, Track::default(), Track::default()],
            },
        ],
        ..Default::default()
    };
    model.validate().unwrap();
    let clips: Vec<_> = (0..2)
        .map(|i| compress(&model, i, &Settings::default()).unwrap().0)
        .collect();
    model.clips.clear();
    let bytes = sinew_formats::write_snw(&model, &clips).unwrap();
    std::fs::write(&path, &bytes).unwrap();
    println!("wrote {path} ({} bytes)", bytes.len());
}
