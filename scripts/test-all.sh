#!/usr/bin/env bash
# Every test: the Rust suite (GPU tests need a Vulkan adapter; lavapipe is
# enough), the Python module's suite (needs numpy, pytest and cma; builds
# and installs the module with pip), then the Slurm study test (needs root;
# installs Slurm if missing), the disk-full test (needs root: it mounts
# a small tmpfs) and the report's browser test (headless Chromium;
# installs chromium if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release
python3 -m pip install --quiet ./python
python3 -m pytest -q python/tests
bash tests/slurm.sh target/release/gpu-align
GPU_ALIGN=target/release/gpu-align bash tests/disk-full.sh
bash tests/report-browser.sh target/release/gpu-align
