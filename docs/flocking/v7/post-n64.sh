#!/bin/bash
# Post-evaluates every pick of senses-n64.toml's study (run into
# study/v7-senses-n64) at N = 64, 256 and 1024 on the grid and the disc,
# 50 trials of keys (2026, k), into study/v7-post-n64/CONDITION-seedS; then
#   python3 docs/flocking/v7/post-table.py study/v7-post-n64
# prints FLOCKING.md's table. GPU_ALIGN names the binary (default gpu-align).
set -euo pipefail
bin=${GPU_ALIGN:-gpu-align}
for c in v6 range proximity both both-speed; do
  for s in 1 2; do
    run=study/v7-senses-n64/$c/seeds-1-2
    "$bin" scaling --genotype $run/seed-$s/best-evolved.json --config $run/config.toml \
      --layouts grid,disc --robots 64,256,1024 --trials 50 --seed 2026 --threads 1 --backend cpu \
      --out study/v7-post-n64/$c-seed$s --force
  done
done
