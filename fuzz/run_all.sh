#!/usr/bin/env bash
# Runs each fuzz target for up to RUNS executions or SECONDS seconds (whichever comes
# first), from the committed small seeds and the generated large ones (fuzz/make_seeds.py).
# Usage, from fuzz/: RUNS=10000000 SECONDS_EACH=1800 [MAX_LEN=N] ./run_all.sh [target ...]
set -euo pipefail
cd "$(dirname "$0")"
runs=${RUNS:-10000000}
secs=${SECONDS_EACH:-1800}
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(texture_decode m3d_read gltf_read snw_read bvh_read fbx_read graph_read)

for t in "${targets[@]}"; do
  case $t in
    texture_decode) seeds=(seeds_gen/textures); len=${MAX_LEN:-65536} ;;
    # seeds/tiny.snw: `cargo run -p sinew-formats --example snw_seed -- fuzz/seeds/tiny.snw`;
    # overlap.snw: tiny.snw with its last section on the skeleton's bytes. The BVH seeds:
    # unusual.bvh, joints without channels (channelless.bvh), a 150-deep chain.
    bvh_read) mkdir -p seeds_bvh && cp seeds/*.bvh seeds_bvh/; seeds=(seeds_bvh); len=${MAX_LEN:-65536} ;;
    # Seeded with the shared FBX files (3ds Max, Maya, Blender; binary and ASCII), the
    # malformed corpus and the test file with in-between shapes and vertex colours.
    fbx_read) mkdir -p seeds_fbx && cp ../../shared/data/fbx/*.fbx ../crates/sinew-formats/tests/malformed_fbx/*.fbx ../crates/sinew-formats/tests/data/*.fbx seeds_fbx/; seeds=(seeds_fbx); len=${MAX_LEN:-1048576} ;;
    # Seeded with the shipped demo graph and the malformed graph corpus.
    graph_read) mkdir -p seeds_graph && cp ../crates/sinew-formats/graphs/*.json ../crates/sinew-formats/tests/malformed_graph/*.json seeds_graph/; seeds=(seeds_graph); len=${MAX_LEN:-65536} ;;
    snw_read) mkdir -p seeds_snw && cp seeds/*.snw seeds_snw/; seeds=(seeds_snw); len=${MAX_LEN:-65536} ;;
    # Large enough for the generated seeds whole (demo.m3d ~3 MB, demo.glb ~1.2 MB).
    *) seeds=(seeds seeds_gen/models); len=${MAX_LEN:-4194304} ;;
  esac
  mkdir -p "corpus/$t"
  echo "== $t: up to $runs runs or $secs s, -max_len=$len"
  RUSTC_BOOTSTRAP=1 cargo fuzz run -s none "$t" "corpus/$t" "${seeds[@]}" -- \
    -runs="$runs" -max_total_time="$secs" -max_len="$len" -print_final_stats=1 2>&1 \
    | grep -E "^(#[0-9]+\s+(DONE|INITED)|Done|stat::|==|SUMMARY|panicked|thread)" || true
done
