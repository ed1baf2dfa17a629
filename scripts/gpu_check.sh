#!/usr/bin/env bash
# The prepared GPU check for a session that is lent a GPU machine (issues 4 and 5): builds
# in release, runs the renderer's GPU tests on the real adapter, then times the compute
# skinning of 1,000 soldier instances per frame. Needs ../shared/data beside the checkout
# (copied in as ./shared-data when the tree is sent to the device; see the README).
set -euo pipefail
cd "$(dirname "$0")/.."
data=${SINEW_DATA:-../shared/data}
[ -d "$data" ] || data=shared-data
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
cargo test --release -p sinew-render --test gpu 2>&1 | tail -n 5
cargo run --release -p sinew-render --example compute_bench -- "$data/soldier/soldier.m3d" 1000
