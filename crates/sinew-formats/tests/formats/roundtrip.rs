//! M3D write → read gives back the same model, bit for bit.

use glam::{Quat, Vec3};
use proptest::prelude::*;
use sinew::Model;
use sinew_formats::{read_m3d, write_m3d};
use sinew_offline::demo;

fn bits(m: &Model) -> Vec<u32> {
    let mesh = &m.meshes[0];
    let mut v: Vec<f32> = Vec::new();
    v.extend(mesh.positions.iter().flat_map(|p| p.to_array()));
    v.extend(mesh.normals.iter().flat_map(|p| p.to_array()));
    v.extend(mesh.tangents.iter().flat_map(|p| p.to_array()));
    v.extend(mesh.uvs.iter().flat_map(|p| p.to_array()));
    v.extend(mesh.weights.iter().flatten());
    v.extend(
        m.skins[0]
            .inverse_binds
            .iter()
            .flat_map(|x| x.to_cols_array()),
    );
    for c in &m.clips {
        for t in &c.tracks {
            v.extend(&t.translation.times);
            v.extend(t.translation.values.iter().flat_map(|x| x.to_array()));
            v.extend(t.rotation.values.iter().flat_map(|x| x.to_array()));
            v.extend(t.scale.values.iter().flat_map(|x| x.to_array()));
        }
    }
    v.into_iter().map(f32::to_bits).collect()
}

fn round_trip(m: &Model) -> Model {
    let text = write_m3d(m).unwrap();
    let back = read_m3d("written.m3d", text.as_bytes()).unwrap();
    assert_eq!(write_m3d(&back).unwrap(), text, "writing is not stable");
    back
}

#[test]
fn demo_round_trips_exactly() {
    let m = demo::build();
    let back = round_trip(&m);
    // M3D has no bone or mesh names: the reader numbers bones and calls the mesh "mesh".
    let mut expected = m.clone();
    expected.skeleton.names = (0..m.skeleton.len()).map(|k| format!("bone{k}")).collect();
    expected.meshes[0].name = "mesh".into();
    expected.skins[0].name = "skin".into();
    assert_eq!(back, expected);
    assert_eq!(bits(&back), bits(&m));
}

#[test]
fn tiny_file_round_trips() {
    let src = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/tiny.m3d")).unwrap();
    let m = read_m3d("tiny.m3d", &src).unwrap();
    let back = round_trip(&m);
    assert_eq!(back, m);
    assert_eq!(bits(&back), bits(&m));
}

#[test]
fn writer_refuses_what_m3d_cannot_hold() {
    let mut m = demo::build();
    m.materials[0].name = "two words".into();
    assert!(
        write_m3d(&m)
            .unwrap_err()
            .to_string()
            .contains("without spaces")
    );
    let mut m = demo::build();
    m.handedness = sinew::Handedness::Right;
    assert!(
        write_m3d(&m)
            .unwrap_err()
            .to_string()
            .contains("left-handed")
    );
    let mut m = demo::build();
    m.clips[0].tracks[3].rotation.times[0] = 0.01;
    assert!(write_m3d(&m).is_err());
}

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        any::<f32>().prop_filter("finite", |v| v.is_finite()),
        Just(-0.0f32),
        Just(f32::MIN_POSITIVE),
        Just(1e-45f32),
        Just(f32::MAX),
        -1e3f32..1e3,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn arbitrary_floats_survive(vals in proptest::collection::vec(any_f32(), 40)) {
        let mut m = demo::build();
        m.clips.truncate(1);
        for (i, v) in vals.iter().enumerate() {
            m.meshes[0].positions[i] = Vec3::new(*v, -*v, v * 0.5);
            m.meshes[0].weights[i][3] = v.abs();
            m.clips[0].tracks[0].translation.values[i % 2] = Vec3::splat(*v);
            m.clips[0].tracks[1].rotation.values[i % 2] = Quat::from_xyzw(*v, 0.0, 0.0, 1.0);
        }
        let text = write_m3d(&m).unwrap();
        let back = read_m3d("p.m3d", text.as_bytes()).unwrap();
        prop_assert_eq!(bits(&back), bits(&m));
    }
}
