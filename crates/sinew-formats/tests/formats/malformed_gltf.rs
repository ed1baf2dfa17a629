//! The malformed-glTF corpus (`tests/malformed_gltf`, made by its `generate.py`): every file
//! gets an error naming the JSON path (or GLB part) and what is wrong; nothing panics; no
//! file makes the importer allocate much more than its own size.

use std::path::PathBuf;

use sinew_formats::read_gltf;

use crate::largest_alloc;

use crate::corpus;

#[test]
fn the_valid_base_file_loads() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/tiny.glb");
    let m = read_gltf("tiny.glb", &std::fs::read(p).unwrap(), None).unwrap();
    assert_eq!((m.vertex_count(), m.clips.len(), m.skins.len()), (6, 1, 1));
}

#[test]
fn every_malformed_gltf_gets_a_located_error() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed_gltf");
    let mut checked = 0;
    for (name, path, fragment) in corpus::expected(&dir) {
        let bytes = std::fs::read(dir.join(&name)).unwrap();
        let (err, largest) = corpus::refused(&name, || read_gltf(&name, &bytes, Some(&dir)));
        let msg = err.to_string();
        assert!(msg.starts_with(&format!("{name}: ")), "{name}: {msg}");
        assert!(
            err.path.contains(&path),
            "{name}: expected path '{path}', got: {msg}"
        );
        assert!(
            msg.contains(&fragment),
            "{name}: expected '{fragment}' in: {msg}"
        );
        assert!(
            largest <= 64 * bytes.len().max(4096),
            "{name}: allocated {largest} bytes at once for a {}-byte file",
            bytes.len()
        );
        checked += 1;
    }
    assert!(checked >= 25, "only {checked} malformed files");
}

#[test]
fn allocations_are_measured_per_thread() {
    largest_alloc::other_threads_do_not_count();
}
