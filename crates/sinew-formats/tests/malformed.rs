//! The malformed-M3D corpus (`tests/malformed`, made by its `generate.py`): every file gives
//! an error at the expected line with the expected message, nothing panics, and no file
//! makes the reader allocate much more than its own size.

use std::path::PathBuf;

use sinew_formats::read_m3d;

#[path = "support/largest_alloc.rs"]
mod largest_alloc;

#[global_allocator]
static GLOBAL: largest_alloc::Largest = largest_alloc::Largest;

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
    let expected = std::fs::read_to_string(dir().join("EXPECTED")).unwrap();
    let mut checked = 0;
    for row in expected
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let mut cols = row.splitn(3, '\t');
        let (name, line, fragment) = (
            cols.next().unwrap(),
            cols.next().unwrap(),
            cols.next().unwrap(),
        );
        assert!(
            !fragment.is_empty(),
            "{name}: EXPECTED needs a message fragment"
        );
        let bytes = std::fs::read(dir().join(name)).unwrap();
        largest_alloc::reset();
        let result = std::panic::catch_unwind(|| read_m3d(name, &bytes));
        let largest = largest_alloc::largest();
        let err = match result {
            Err(_) => panic!("{name}: the reader panicked"),
            Ok(Ok(_)) => panic!("{name}: loaded without error"),
            Ok(Err(e)) => e,
        };
        let msg = err.to_string();
        let prefix = format!("{name}:{line}:");
        assert!(
            msg.starts_with(&prefix),
            "{name}: expected the error at line {line}, got: {msg}"
        );
        assert!(
            msg.contains(fragment),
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
    let files = std::fs::read_dir(dir())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "m3d")
        })
        .count();
    assert_eq!(files, checked, "every corpus file has an expectation");
}

#[test]
fn allocations_are_measured_per_thread() {
    largest_alloc::other_threads_do_not_count();
}
