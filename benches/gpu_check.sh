#!/usr/bin/env bash
# GPU check: builds the GPU backend, checks CPU/GPU agreement (the gridweave-gpu tests: the
# interleave pass bit for bit, triangles and volumes within their stated tolerances), then
# times interleaved against accumulation on a triangle scene (1920x1080, 16 spp) and volume
# slicing of CThead at 512x512 with 20/60/120 planes, plain and interleaved (2x2 classes),
# plus the compute ray marcher: the paper's frame-rate comparison (Keller & Heidrich 2001,
# §3.3: > 30 fps at 20 planes, 18 against 20 fps at 120 planes on an SGI Octane VPro).
#
# usage: benches/gpu_check.sh [--quick] [--repeat N]
#   --quick   quarter-size images (for software Vulkan such as lavapipe)
# GRIDWEAVE_GPU_BACKENDS restricts the wgpu backends (vulkan, metal, dx12, gl).
set -euo pipefail
cd "$(dirname "$0")/.."
data=${GRIDWEAVE_VOLUMES:-../shared/data/volumes}
[ -d "$data" ] || [ ! -d shared/data/volumes ] || data=shared/data/volumes

echo "== build"
cargo build --release -p gridweave-gpu --example gpu_check

echo "== CPU/GPU agreement (tests must find an adapter)"
GRIDWEAVE_REQUIRE_GPU=1 cargo test --release -p gridweave-gpu -- --test-threads=1 2>&1 \
    | grep -E "^test |test result|SKIPPED|panicked" || { echo "agreement tests failed" >&2; exit 1; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=("$@")
if [ -f "$data/CThead.u16be.raw.gz" ]; then
    gzip -dc "$data/CThead.u16be.raw.gz" > "$tmp/cthead.raw"
    args+=(--cthead "$tmp/cthead.raw")
else
    echo "note: $data/CThead.u16be.raw.gz not found; volume timings skipped" >&2
fi

echo "== timings (machine: $(nproc) CPUs, $(uname -m); commit $(git rev-parse --short HEAD 2>/dev/null || echo '?'))"
target/release/examples/gpu_check "${args[@]}"
