//! The malformed-BVH corpus (`tests/malformed_bvh`, made by its `generate.py`): every file
//! gives an error at the line the generator marked, with the expected message; nothing
//! panics, and no file makes the reader allocate much more than its own size.

use std::path::PathBuf;

use sinew_formats::bvh::read_bvh_file;

use crate::largest_alloc;

use crate::corpus;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed_bvh")
}

#[test]
fn the_valid_base_file_loads() {
    let m = read_bvh_file(&dir().join("valid.bvh")).unwrap();
    assert_eq!(m.skeleton.names, ["hips", "leg", "leg End"]);
    assert_eq!(m.clips.len(), 1);
    let (t0, t1) = m.clips[0].time_range();
    assert!(
        (t0, (t1 - 0.033333).abs() < 1e-6) == (0.0, true),
        "{t0} {t1}"
    );
}

#[test]
fn every_malformed_bvh_file_gets_a_located_error() {
    let mut checked = 0;
    for (name, line, fragment) in corpus::expected(&dir()) {
        let path = dir().join(&name);
        let size = std::fs::metadata(&path).unwrap().len() as usize;
        let (err, largest) = corpus::refused(&name, || read_bvh_file(&path));
        let msg = err.to_string();
        let prefix = format!("{}:{line}:", path.display());
        assert!(
            msg.starts_with(&prefix),
            "{name}: expected the error at line {line}, got: {msg}"
        );
        assert!(err.column >= 1, "{name}: no column in {msg}");
        assert!(
            msg.contains(&fragment),
            "{name}: expected '{fragment}' in: {msg}"
        );
        // Tokens and the model take some times the text; no count may allocate ahead.
        assert!(
            largest <= 64 * size + 4096,
            "{name}: allocated {largest} bytes at once for a {size}-byte file"
        );
        checked += 1;
    }
    assert!(checked >= 25, "only {checked} cases in EXPECTED");
    let files = corpus::files(&dir(), "bvh", &["valid.bvh"]);
    assert_eq!(files, checked, "every corpus file has an expectation");
}

#[test]
fn allocations_are_measured_per_thread() {
    largest_alloc::other_threads_do_not_count();
}

#[test]
fn a_file_past_the_joint_limit_is_refused_where_it_passes_it() {
    // 65,537 nested joints (one past `MAX_JOINTS`): refused at the joint that passes it,
    // without recursion (a deep file cannot overflow the stack).
    let n = sinew_formats::bvh::MAX_JOINTS + 1;
    let mut text = String::from("HIERARCHY\nROOT j\n{\nOFFSET 0 0 0\n");
    for _ in 1..n {
        text.push_str("JOINT j\n{\nOFFSET 0 1 0\n");
    }
    let e = sinew_formats::bvh::read_bvh("deep.bvh", &text).unwrap_err();
    assert_eq!(e.line, 2 + 3 * (n - 1), "{e}");
    assert!(e.to_string().contains("more than 65536 joints"), "{e}");
}
