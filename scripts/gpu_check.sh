#!/usr/bin/env bash
# The prepared GPU check for a session that is lent a GPU machine: builds in release, runs
# the renderer's GPU tests on the real adapter (deformation included), then `sinew bench
# --gpu`: 1,000 soldier instances skinned by the compute pass (linear and dual quaternion)
# against a GPU copy of the same bytes, and drawn instanced. Needs ../shared/data beside the
# checkout (copied in as ./shared-data when the tree is sent to the device; see the README).
set -euo pipefail
cd "$(dirname "$0")/.."
data=${SINEW_DATA:-../shared/data}
[ -d "$data" ] || data=shared-data
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
SINEW_DATA="$data" cargo test --release -p sinew-render --test gpu --test deform_gpu 2>&1 | tail -n 8
cargo run --release -p sinew-cli -- bench --gpu "$data/soldier/soldier.m3d" --instances 1000
cargo run --release -p sinew-cli -- bench --gpu "$data/soldier/soldier.m3d" --instances 1000 --json
