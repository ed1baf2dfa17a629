//! The runner of the test files whose tests may need what a machine lacks (`../shared/data`,
//! a GPU adapter, Xvfb, node and the glTF Validator). Such a test returns [`Skip`] with its
//! reason and shows as *ignored*, with the reason, in the runner's own summary, never as
//! passed; under `CI=true` a skip is a failure. Test files that use it are
//! `harness = false` targets with `sinew-reference` as a dev-dependency.

use std::path::PathBuf;

use libtest_mimic::{Arguments, Completion, Failed, Trial};

/// Why a test could not run here.
#[derive(Debug)]
pub struct Skip(pub String);

/// What a test returns: `Ok` when it ran (its assertions panic on failure), `Err` when it
/// could not run.
pub type Outcome = Result<(), Skip>;

/// True under CI (`CI=true`), where nothing may be skipped.
pub fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

/// One test: its name and its function.
pub type Test = (&'static str, fn() -> Outcome);

/// Runs the named tests (filters and flags as `cargo test` passes them) and exits.
pub fn run(tests: &[Test]) -> ! {
    let args = Arguments::from_args();
    let trials = tests
        .iter()
        .map(|&(name, f)| {
            Trial::ignorable_test(name, move || match f() {
                Ok(()) => Ok(Completion::Completed),
                Err(Skip(why)) if ci() => Err(Failed::from(format!(
                    "CI=true, and this test could not run: {why}"
                ))),
                Err(Skip(why)) => Ok(Completion::ignored_with(format!("skipped: {why}"))),
            })
        })
        .collect();
    libtest_mimic::run(&args, trials).exit()
}

/// The shared data folder beside the checkout (or `$SINEW_DATA`).
pub fn data_dir() -> PathBuf {
    if let Ok(d) = std::env::var("SINEW_DATA") {
        return PathBuf::from(d);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data")
}

/// A file under the shared data folder, or a [`Skip`] naming it.
pub fn shared_file(rel: &str) -> Result<PathBuf, Skip> {
    let p = data_dir().join(rel);
    if p.exists() {
        Ok(p)
    } else {
        Err(Skip(format!(
            "{} not found (tests on shared data need ../shared/data)",
            p.display()
        )))
    }
}
