//! Format errors are typed: callers can tell a syntax error from an invalid model, a limit,
//! an escape from the model's folder or an I/O failure, and each still carries its place.

use sinew_formats::{GltfErrorKind, M3dErrorKind, read_gltf, read_m3d, write_glb, write_m3d};

#[test]
fn m3d_errors_carry_a_kind_and_a_place() {
    let text = write_m3d(&sinew_offline::demo::build()).unwrap();
    // A bad number on some line: a syntax error at that line and column.
    let at = text.find("Pos:").unwrap();
    let mut bad = text.clone();
    bad.replace_range(at + 5..at + 6, "x");
    let e = read_m3d("bad.m3d", bad.as_bytes()).unwrap_err();
    assert!(matches!(e.kind, M3dErrorKind::Syntax(_)), "{e}");
    let line = text[..at].matches('\n').count() + 1;
    assert_eq!(e.line, line, "{e}");
    assert!(
        e.to_string().starts_with(&format!("bad.m3d:{line}:")),
        "{e}"
    );
    // A missing file: I/O, no line.
    let e = sinew_formats::read_m3d_file(std::path::Path::new("/nonexistent/x.m3d")).unwrap_err();
    assert!(matches!(e.kind, M3dErrorKind::Io(_)) && e.line == 0, "{e}");
    // Writing what M3D cannot hold (a right-handed model).
    let right = sinew_formats::convert::to_right_handed(&sinew_offline::demo::build());
    let e = write_m3d(&right).unwrap_err();
    assert!(matches!(e.kind, M3dErrorKind::Unsupported(_)), "{e}");
}

#[test]
fn gltf_errors_carry_a_kind_and_a_place() {
    let e = read_gltf("bad.gltf", b"{\"asset\": ", None).unwrap_err();
    assert!(matches!(e.kind, GltfErrorKind::Syntax(_)), "{e}");
    assert!(e.path.starts_with("JSON line 1"), "{e}");
    let outside = br#"{"asset": {"version": "2.0"}, "buffers": [{"uri": "../../etc/passwd", "byteLength": 4}]}"#;
    let dir = std::env::temp_dir();
    let e = read_gltf("out.gltf", outside, Some(&dir)).unwrap_err();
    assert!(matches!(e.kind, GltfErrorKind::Outside(_)), "{e}");
    assert_eq!(e.path, "/buffers/0/uri");
    let v1 = br#"{"asset": {"version": "1.0"}}"#;
    let e = read_gltf("old.gltf", v1, None).unwrap_err();
    assert!(matches!(e.kind, GltfErrorKind::Unsupported(_)) && e.path == "/asset/version");
    let e = write_glb(&sinew_offline::demo::build(), &mut Vec::new()).unwrap_err();
    assert!(matches!(e.kind, GltfErrorKind::Unsupported(_)), "{e}");
}
