//! The malformed-M3D corpus (`tests/malformed`, made by its `generate.py`): every file gives
//! an error at the expected line with the expected message, nothing panics, and no file
//! makes the reader allocate much more than its own size.

use std::path::PathBuf;

use sinew_formats::read_m3d;

use crate::largest_alloc;

use crate::corpus;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed")
}

#[test]
fn the_valid_base_file_loads() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/tiny.m3d");
    let m = read_m3d("tiny.m3d", &std::fs::read(p).unwrap()).unwrap();
    assert_eq!(
        (
            m.vertex_count(),
            m.triangle_count(),
            m.skeleton.len(),
            m.clips.len()
        ),
        (4, 2, 2, 1)
    );
    assert_eq!(m.materials[1].normal_map, None);
    assert!(m.materials[1].alpha_clip);
}

#[test]
fn every_malformed_file_gets_a_located_error() {
    let mut checked = 0;
    for (name, line, fragment) in corpus::expected(&dir()) {
        let bytes = std::fs::read(dir().join(&name)).unwrap();
        let (err, largest) = corpus::refused(&name, || read_m3d(&name, &bytes));
        let msg = err.to_string();
        let prefix = format!("{name}:{line}:");
        assert!(
            msg.starts_with(&prefix),
            "{name}: expected the error at line {line}, got: {msg}"
        );
        assert!(
            msg.contains(&fragment),
            "{name}: expected '{fragment}' in: {msg}"
        );
        assert!(err.column >= 1, "{name}: no column in {msg}");
        // The model itself needs a few times the text's size; nothing may follow a header count.
        assert!(
            largest <= 64 * bytes.len() + 4096,
            "{name}: allocated {largest} bytes at once for a {}-byte file",
            bytes.len()
        );
        checked += 1;
    }
    assert!(checked >= 25, "only {checked} malformed files");
    let files = corpus::files(&dir(), "m3d", &[]);
    assert_eq!(files, checked, "every corpus file has an expectation");
}

#[test]
fn allocations_are_measured_per_thread() {
    largest_alloc::other_threads_do_not_count();
}
