#!/bin/bash
# Post-evaluates every pick of senses-n16.toml's study (run into
# study/v7-senses-n16) at N = 64 and 256 on the grid and the disc, 50
# trials of keys (2026, k), into study/v7-post-n16/CONDITION-seedS; then
#   python3 docs/flocking/v7/post-table.py study/v7-post-n16
# prints FLOCKING.md's table.
set -euo pipefail
for c in v6 range proximity both both-speed; do
  for s in 1 2 3; do
    run=study/v7-senses-n16/$c/seeds-1-3
    gpu-align scaling --genotype $run/seed-$s/best-evolved.json --config $run/config.toml \
      --layouts grid,disc --robots 64,256 --trials 50 --seed 2026 --threads 1 --backend cpu \
      --out study/v7-post-n16/$c-seed$s --force
  done
done
