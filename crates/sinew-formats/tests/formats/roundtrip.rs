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
    // Names with spaces are written as tokens (the asset file keeps them whole).
    let mut m = demo::build();
    m.materials[0].name = "two words".into();
    assert!(write_m3d(&m).unwrap().contains("Name: two_words\n"));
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

/// Names M3D cannot hold come back from the asset file beside it: bone names, a material
/// name with spaces (written as a token), the skin's name, and meshes written one after the
/// other as M3D's one mesh, split back apart with their own vertices, triangles and subsets.
#[test]
fn names_and_meshes_survive_m3d_through_the_asset_file() {
    let mut m = demo::build();
    m.materials[1].name = "two words".into();
    m.skins[0].name = "rig".into();
    // The demo's mesh as three meshes, one per subset (each subset's vertices and triangles
    // are contiguous).
    let whole = m.meshes[0].clone();
    let parts: Vec<sinew::Mesh> = whole
        .subsets
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let v = s.vertex_start as usize..(s.vertex_start + s.vertex_count) as usize;
            let f = 3 * s.face_start as usize..3 * (s.face_start + s.face_count) as usize;
            sinew::Mesh {
                name: format!("part {k}"),
                skin: whole.skin,
                positions: whole.positions[v.clone()].to_vec().into(),
                normals: whole.normals[v.clone()].to_vec().into(),
                tangents: whole.tangents[v.clone()].to_vec().into(),
                uvs: whole.uvs[v.clone()].to_vec().into(),
                joints: whole.joints[v.clone()].to_vec().into(),
                weights: whole.weights[v.clone()].to_vec().into(),
                indices: whole.indices[f]
                    .iter()
                    .map(|i| i - s.vertex_start)
                    .collect::<Vec<u32>>()
                    .into(),
                subsets: vec![sinew::Subset {
                    vertex_start: 0,
                    face_start: 0,
                    ..*s
                }],
                ..sinew::Mesh::default()
            }
        })
        .collect();
    assert_eq!(parts.len(), 3);
    m.meshes = parts;
    let d = std::env::temp_dir().join(format!("sinew-m3d-names-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let path = d.join("parts.m3d");
    sinew_formats::save(&m, &path).unwrap();
    // The M3D text itself has one mesh and numbered bones.
    let plain = read_m3d("parts.m3d", &std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(plain.meshes.len(), 1);
    assert_eq!(plain.skeleton.names[0], "bone0");
    assert_eq!(plain.materials[1].name, "two_words");
    let back = sinew_formats::m3d::read_m3d_file(&path).unwrap();
    assert_eq!(back.skeleton.names, m.skeleton.names);
    assert_eq!(back.materials[1].name, "two words");
    assert_eq!(back.skins[0].name, "rig");
    assert_eq!(back.meshes.len(), 3);
    for (a, b) in back.meshes.iter().zip(&m.meshes) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.positions.to_vec(), b.positions.to_vec(), "{}", a.name);
        assert_eq!(a.indices.to_vec(), b.indices.to_vec(), "{}", a.name);
        assert_eq!(a.joints.to_vec(), b.joints.to_vec(), "{}", a.name);
        let (sa, sb) = (&a.subsets[0], &b.subsets[0]);
        assert_eq!(
            (
                sa.vertex_start,
                sa.vertex_count,
                sa.face_start,
                sa.face_count,
                sa.material
            ),
            (
                sb.vertex_start,
                sb.vertex_count,
                sb.face_start,
                sb.face_count,
                sb.material
            )
        );
    }
    // An asset file that does not fit the M3D is a warning and the numbered names stay.
    std::fs::write(
        d.join("parts.asset.json"),
        r#"{"names": {"bones": ["a", "b"]}}"#,
    )
    .unwrap();
    let odd = sinew_formats::m3d::read_m3d_file(&path).unwrap();
    assert_eq!(odd.skeleton.names[0], "bone0");
    assert!(
        odd.warnings
            .iter()
            .any(|w| w.contains("names.bones: 2 names for 22")),
        "{:?}",
        odd.warnings
    );
    std::fs::remove_dir_all(&d).ok();
}

/// A model without meshes (a skeleton and its motion) and one with an empty mesh still write
/// as M3D: the empty mesh is left out with a note.
#[test]
fn models_without_vertices_write_as_m3d() {
    let mut m = demo::build();
    m.meshes.clear();
    let (prepared, _) = sinew_formats::convert::prepare_for_m3d(&m).unwrap();
    let text = write_m3d(&prepared).unwrap();
    assert!(text.contains("#Vertices 0"), "{}", &text[..200]);

    let mut m = demo::build();
    m.meshes.push(sinew::Mesh {
        name: "nothing".into(),
        skin: Some(0),
        ..sinew::Mesh::default()
    });
    let (prepared, notes) = sinew_formats::convert::prepare_for_m3d(&m).unwrap();
    assert!(
        notes
            .iter()
            .any(|n| n.contains("mesh 'nothing' has no vertices")),
        "{notes:?}"
    );
    assert_eq!(prepared.meshes.len(), 1);
    write_m3d(&prepared).unwrap();
}

/// Hostile `names.meshes` in an asset file: counts past the M3D mesh's, counts that do not
/// add up, too many meshes, a count near `u64::MAX`; each is a warning, the mesh stays
/// whole, and the other names still apply.
#[test]
fn asset_file_mesh_lists_that_do_not_fit_are_warnings() {
    let d = std::env::temp_dir().join(format!("sinew-m3d-hostile-names-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let path = d.join("demo.m3d");
    std::fs::write(&path, write_m3d(&demo::build()).unwrap()).unwrap();
    let plain = read_m3d("demo.m3d", &std::fs::read(&path).unwrap()).unwrap();
    let (v, t, s) = (
        plain.meshes[0].vertex_count(),
        plain.meshes[0].triangle_count(),
        plain.meshes[0].subsets.len(),
    );
    let huge = u64::MAX;
    for (meshes, words) in [
        (
            format!(
                r#"[{{"name":"a","vertices":{},"triangles":{t},"subsets":{s}}}]"#,
                v + 1
            ),
            "at most",
        ),
        (
            format!(r#"[{{"name":"a","vertices":{v},"triangles":{t},"subsets":{huge}}}]"#),
            "at most",
        ),
        (
            format!(
                r#"[{{"name":"a","vertices":{v},"triangles":{t},"subsets":{s}}},{{"name":"b","vertices":1,"triangles":0,"subsets":0}}]"#
            ),
            "run past",
        ),
        (
            r#"[{"name":"a","vertices":1,"triangles":0,"subsets":0}]"#.to_string(),
            "in all",
        ),
        (
            format!(
                r#"[{}]"#,
                vec![r#"{"name":"x","vertices":0,"triangles":0,"subsets":0}"#; v + 1].join(",")
            ),
            "meshes for",
        ),
        ("[]".to_string(), "meshes for"),
        (r#"[{"name":3}]"#.to_string(), "expected a string"),
    ] {
        std::fs::write(
            d.join("demo.asset.json"),
            format!(
                r#"{{"names": {{"bones": {}, "meshes": {meshes}}}}}"#,
                serde_json::json!(
                    plain
                        .skeleton
                        .names
                        .iter()
                        .map(|n| format!("{n}!"))
                        .collect::<Vec<_>>()
                )
            ),
        )
        .unwrap();
        let back = sinew_formats::m3d::read_m3d_file(&path).unwrap();
        assert_eq!(back.meshes.len(), 1, "{meshes}");
        assert_eq!(back.meshes[0].vertex_count(), v);
        assert_eq!(
            back.skeleton.names[0],
            format!("{}!", plain.skeleton.names[0]),
            "bones still named"
        );
        assert!(
            back.warnings
                .iter()
                .any(|w| w.contains("names.meshes") && w.contains(words)),
            "{meshes}: {:?}",
            back.warnings
        );
    }
    std::fs::remove_dir_all(&d).ok();
}
