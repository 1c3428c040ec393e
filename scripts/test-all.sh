#!/usr/bin/env bash
# Every test: the Rust suite (GPU tests need a Vulkan adapter; lavapipe is
# enough), then the Slurm study test (needs root; installs Slurm if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release
bash tests/slurm.sh target/release/gpu-align
