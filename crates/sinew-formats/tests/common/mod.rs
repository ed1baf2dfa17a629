//! Test helpers: locating `../shared/data` (skipped loudly when absent, a failure under CI).

#![allow(dead_code)]

use std::path::PathBuf;

/// The shared data folder beside the checkout (or `$SINEW_DATA`).
pub fn data_dir() -> PathBuf {
    if let Ok(d) = std::env::var("SINEW_DATA") {
        return PathBuf::from(d);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data")
}

/// A file under the shared data folder, or `None` (with a SKIPPED line) when it is absent.
/// Under CI (`CI=true`) a missing file is a test failure.
pub fn shared_file(rel: &str, test: &str) -> Option<PathBuf> {
    let p = data_dir().join(rel);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
        panic!(
            "{test}: CI=true but shared data file {} is missing",
            p.display()
        );
    }
    eprintln!(
        "SKIPPED {test}: {} not found (tests on shared data need ../shared/data)",
        p.display()
    );
    None
}
