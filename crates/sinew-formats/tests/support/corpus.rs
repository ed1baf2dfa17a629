//! The malformed corpora's shared steps: the rows of an `EXPECTED` file, one file read with
//! panics caught and its largest single allocation measured (on this thread), and the count
//! of corpus files that the rows must cover.

use std::path::Path;

use crate::largest_alloc;

/// The rows of `dir/EXPECTED`: file name, where the error is (a line, a JSON path) and a
/// message fragment; comments and blank lines skipped. A row without its place or fragment
/// fails the test.
pub fn expected(dir: &Path) -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(dir.join("EXPECTED")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|row| {
            let mut cols = row.splitn(3, '\t');
            let name = cols.next().unwrap_or("").to_string();
            let (place, fragment) = (cols.next().unwrap_or(""), cols.next().unwrap_or(""));
            assert!(
                !place.is_empty() && !fragment.is_empty(),
                "{name}: EXPECTED needs a place and a message fragment"
            );
            (name, place.to_string(), fragment.to_string())
        })
        .collect()
}

/// Runs `read` on corpus file `name`, which must refuse it with an error and not panic;
/// returns the error and the largest single allocation the read made.
pub fn refused<T, E>(name: &str, read: impl FnOnce() -> Result<T, E>) -> (E, usize) {
    largest_alloc::reset();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read));
    let largest = largest_alloc::largest();
    match result {
        Err(_) => panic!("{name}: the reader panicked"),
        Ok(Ok(_)) => panic!("{name}: loaded without error"),
        Ok(Err(e)) => (e, largest),
    }
}

/// Files in `dir` with extension `ext`, but `except` (not every corpus counts its files).
#[allow(dead_code)]
pub fn files(dir: &Path, ext: &str, except: &[&str]) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .filter(|p| {
            !p.file_name()
                .is_some_and(|n| except.iter().any(|x| n == *x))
        })
        .count()
}
