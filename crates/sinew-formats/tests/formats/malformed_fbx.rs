//! The malformed-FBX corpus (`tests/malformed_fbx`, made by its `generate.py`): every file is
//! refused with an error that names it and carries the expected message; nothing panics.

use std::path::PathBuf;

use sinew_formats::{FbxErrorKind, read_fbx_file};

use crate::corpus;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed_fbx")
}

#[test]
fn the_valid_base_file_loads() {
    let m = read_fbx_file(&dir().join("valid.fbx")).unwrap();
    assert_eq!((m.vertex_count(), m.triangle_count()), (3, 1));
    assert_eq!(m.skeleton.names, ["RootNode", "Tri"]);
    // The triangle is the file's: (0,0,0), (1,0,0), (0,1,0), placed at its node.
    let p = &m.meshes[0].positions;
    assert!(p.contains(&glam::Vec3::X) && p.contains(&glam::Vec3::Y));
}

#[test]
fn every_malformed_fbx_file_gets_an_error() {
    let mut checked = 0;
    for (name, place, fragment) in corpus::expected(&dir()) {
        let path = dir().join(&name);
        let (err, _) = corpus::refused(&name, || read_fbx_file(&path));
        let msg = err.to_string();
        assert!(
            msg.starts_with(&format!("{}: ", path.display())),
            "{name}: the error does not name the file: {msg}"
        );
        assert!(matches!(err.kind, FbxErrorKind::Parse(_)), "{name}: {msg}");
        let expected_place = if place == "-" { "" } else { place.as_str() };
        assert_eq!(err.path, expected_place, "{name}: the place named: {msg}");
        assert!(
            msg.contains(&fragment),
            "{name}: expected '{fragment}' in: {msg}"
        );
        checked += 1;
    }
    assert!(checked >= 6, "only {checked} cases in EXPECTED");
    let files = corpus::files(&dir(), "fbx", &["valid.fbx"]);
    assert_eq!(files, checked, "every corpus file has an expectation");
}

#[test]
fn a_folder_and_a_missing_file_are_refused_before_parsing() {
    for path in [dir(), dir().join("no such file.fbx")] {
        let err = read_fbx_file(&path).unwrap_err();
        assert!(matches!(err.kind, FbxErrorKind::Io(_)), "{err}");
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
    }
}
