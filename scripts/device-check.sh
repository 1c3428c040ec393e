#!/usr/bin/env bash
# The real-GPU check, for a machine that has a GPU but no Rust toolchain.
# Build here first:   cargo build --release && cargo test --release --no-run
# then carry target/release/gpu-align and the suite test binary there and run
#   bash scripts/device-check.sh [OUT_DIR]
# The machine needs a Vulkan loader (libvulkan1) and its GPU driver's ICD.
# It lists the adapters, runs the GPU cross-check tests, and writes the
# CPU-vs-GPU throughput as JSON.
set -euo pipefail
out="${1:-${OUT:-.}}"
bin=target/release/gpu-align
suite=$(ls -t target/release/deps/suite-* 2>/dev/null | grep -v '\.d$' | head -n 1)

"$bin" devices | tee "$out/devices.txt"
# No adapter here is a failure, as in CI: the tests never pass by skipping.
"$suite" gpu:: --test-threads 1 2>&1 | tee "$out/gpu-tests.txt"
"$bin" bench --backends cpu,gpu --groups 640,8192,65536 --steps 300 --repeats 5 --json \
    --output "$out/bench.json" --force
cat "$out/bench.json"
