//! An FBX blend channel with an in-between shape, and vertex colours, from a hand-made file
//! (`tests/data/in_between.fbx`): the morphed vertex at each weight is the piecewise-linear
//! blend FBX defines (base at 0 %, the in-between shape at 50 %, the full shape at 100 %),
//! worked out here by hand; the colours are the file's, and both survive GLB (read back by
//! the `gltf` crate) and `.snw`.

use std::path::PathBuf;

use glam::{Vec3, Vec4};
use sinew::Model;
use sinew_formats::read_fbx_file;

fn model() -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/in_between.fbx");
    read_fbx_file(&path).unwrap()
}

/// Vertex 2 with the clip's morph weights at `t` applied to the targets' offsets.
fn vertex_2_at(m: &Model, t: f32) -> Vec3 {
    let mesh = &m.meshes[0];
    let channel = &m.clips[0].morph[0];
    let mut w = vec![0.0; channel.targets];
    channel.sample(t, &mut w);
    let v = (0..mesh.vertex_count())
        .find(|&v| mesh.positions[v] == Vec3::Y)
        .expect("the vertex at (0, 1, 0)");
    let mut p = mesh.positions[v];
    for (k, target) in mesh.morph_targets.iter().enumerate() {
        p += w[k] * target.positions[v];
    }
    p
}

#[test]
fn an_in_between_shape_blends_as_fbx_defines() {
    let m = model();
    assert_eq!(
        m.meshes[0].morph_targets.len(),
        2,
        "two shapes, two targets"
    );
    // The channel's weight goes 0 → 1 over the clip; by hand: at weight w ≤ ½ the vertex
    // moves 2w of the way to the in-between shape's (0, 1, 0); past ½ it goes from there to
    // the full shape's (0, 0, 2) over the second half.
    let by_hand = |w: f32| -> Vec3 {
        let half = Vec3::new(0.0, 1.0, 0.0);
        let full = Vec3::new(0.0, 0.0, 2.0);
        let offset = if w <= 0.5 {
            half * (w / 0.5)
        } else {
            half + (full - half) * ((w - 0.5) / 0.5)
        };
        Vec3::Y + offset
    };
    for t in [0.0, 0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 0.9, 1.0] {
        let got = vertex_2_at(&m, t);
        let want = by_hand(t);
        assert!(
            got.distance(want) < 1e-5,
            "at {t} s: {got} (expected {want})"
        );
    }
}

#[test]
fn vertex_colours_are_the_files_and_survive_glb_and_snw() {
    let m = model();
    let mesh = &m.meshes[0];
    let colour_at = |mesh: &sinew::Mesh, p: Vec3| -> Vec4 {
        let v = (0..mesh.vertex_count())
            .find(|&v| mesh.positions[v].distance(p) < 1e-6)
            .unwrap();
        mesh.colors[v]
    };
    let expected = [
        (Vec3::ZERO, Vec4::new(1.0, 0.0, 0.0, 1.0)),
        (Vec3::X, Vec4::new(0.0, 1.0, 0.0, 0.5)),
        (Vec3::Y, Vec4::new(0.0, 0.0, 1.0, 0.25)),
    ];
    for (p, c) in expected {
        assert_eq!(colour_at(mesh, p), c, "the colour at {p}");
    }

    // GLB, read back by the gltf crate: COLOR_0 at the same positions.
    let glb = sinew_formats::write_glb(&m, &mut Vec::new()).unwrap();
    let (doc, buffers, _) = gltf::import_slice(&glb).unwrap();
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    let positions: Vec<Vec3> = reader.read_positions().unwrap().map(Vec3::from).collect();
    let colours: Vec<Vec4> = (reader.read_colors(0).expect("COLOR_0"))
        .into_rgba_f32()
        .map(Vec4::from)
        .collect();
    for (p, c) in expected {
        let v = positions.iter().position(|q| q.distance(p) < 1e-6).unwrap();
        assert_eq!(colours[v], c, "GLB colour at {p}");
    }

    // .snw: the mesh's colours and the clip's frame rate come back.
    let clips: Vec<_> = (0..m.clips.len())
        .map(|i| {
            sinew_offline::compress::compress(&m, i, &Default::default())
                .unwrap()
                .0
        })
        .collect();
    let bytes = sinew_formats::write_snw(&m, &clips).unwrap();
    let back = sinew_formats::read_snw("in_between.snw", &bytes).unwrap();
    assert_eq!(back.model.meshes[0].colors, mesh.colors);
    assert_eq!(back.clips[0].frame_rate, m.clips[0].frame_rate);
    assert!(m.clips[0].frame_rate.is_some());
    // The file's UnitScaleFactor is 100 (centimetres per unit): a metre a unit, kept.
    assert_eq!(m.unit_meters, Some(1.0));
    assert_eq!(back.model.unit_meters, m.unit_meters);
}
