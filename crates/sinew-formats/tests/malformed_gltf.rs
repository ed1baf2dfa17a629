//! The malformed-glTF corpus (`tests/malformed_gltf`, made by its `generate.py`): every file
//! gets an error naming the JSON path (or GLB part) and what is wrong; nothing panics; no
//! file makes the importer allocate much more than its own size.

use std::path::PathBuf;

use sinew_formats::read_gltf;

#[path = "support/largest_alloc.rs"]
mod largest_alloc;

#[global_allocator]
static GLOBAL: largest_alloc::Largest = largest_alloc::Largest;

#[test]
fn the_valid_base_file_loads() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/tiny.glb");
    let m = read_gltf("tiny.glb", &std::fs::read(p).unwrap(), None).unwrap();
    assert_eq!((m.vertex_count(), m.clips.len(), m.skins.len()), (6, 1, 1));
}

#[test]
fn every_malformed_gltf_gets_a_located_error() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed_gltf");
    let expected = std::fs::read_to_string(dir.join("EXPECTED")).unwrap();
    let mut checked = 0;
    for row in expected
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let mut cols = row.splitn(3, '\t');
        let (name, path, fragment) = (
            cols.next().unwrap(),
            cols.next().unwrap(),
            cols.next().unwrap_or(""),
        );
        assert!(
            !path.is_empty() && !fragment.is_empty(),
            "{name}: EXPECTED needs a path and a message fragment"
        );
        let bytes = std::fs::read(dir.join(name)).unwrap();
        largest_alloc::reset();
        let result = std::panic::catch_unwind(|| read_gltf(name, &bytes, Some(&dir)));
        let largest = largest_alloc::largest();
        let err = match result {
            Err(_) => panic!("{name}: the importer panicked"),
            Ok(Ok(_)) => panic!("{name}: loaded without error"),
            Ok(Err(e)) => e,
        };
        let msg = err.to_string();
        assert!(msg.starts_with(&format!("{name}: ")), "{name}: {msg}");
        assert!(
            err.path.contains(path),
            "{name}: expected path '{path}', got: {msg}"
        );
        assert!(
            msg.contains(fragment),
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
