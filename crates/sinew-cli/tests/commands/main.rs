//! The `sinew` binary end to end, one binary of every command's tests: info, sample,
//! convert (each conversion checked by the Khronos validator and read back), compress,
//! retarget, render and bench. Tests that need `../shared/data`, node or a GPU adapter say
//! so and skip (a failure under `CI=true`).

#[path = "../support/run.rs"]
mod run;

use sinew_reference::harness;

mod bench;
mod cli;
mod compress;
mod conversions;
mod fidelity;
mod graph;
mod humanoid;
mod render_options;
mod retarget;
mod skinning;
mod validator;

fn main() {
    let mut tests: Vec<harness::Test> = Vec::new();
    tests.extend_from_slice(cli::TESTS);
    tests.extend_from_slice(compress::TESTS);
    tests.extend_from_slice(graph::TESTS);

    tests.extend_from_slice(skinning::TESTS);
    tests.extend_from_slice(retarget::TESTS);
    tests.extend_from_slice(humanoid::TESTS);
    tests.extend_from_slice(fidelity::TESTS);
    tests.extend_from_slice(render_options::TESTS);
    tests.extend_from_slice(bench::TESTS);
    tests.extend_from_slice(conversions::TESTS);
    tests.extend_from_slice(validator::TESTS);
    harness::run(&tests)
}
