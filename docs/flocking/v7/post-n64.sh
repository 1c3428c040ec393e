#!/bin/bash
# Post-evaluates every pick of senses-n64.toml's study (run into
# study/v7-senses-n64) at N = 64, 256 and 1024 on the grid and the disc,
# 50 trials of keys (2026, k), into study/v7-post-n64/CONDITION-seedS (its
# scaling.csv copied to docs/flocking/v7/n64-large/post-CONDITION-seedS.csv); then
#   python3 docs/flocking/v7/post-table.py docs/flocking/v7/n64-large grid:64 grid:256 grid:1024 disc:64 disc:256 disc:1024
# prints FLOCKING.md's table. GPU_ALIGN names the binary (default gpu-align).
set -euo pipefail
bin=${GPU_ALIGN:-gpu-align}
for c in v6 range proximity both both-speed; do
  for s in 1 2; do
    run=study/v7-senses-n64/$c/seeds-1-2
    "$bin" scaling --genotype $run/seed-$s/best-evolved.json --config $run/config.toml \
      --layouts grid,disc --robots 64,256,1024 --trials 50 --seed 2026 --threads 1 --backend cpu \
      --out study/v7-post-n64/$c-seed$s --force
    mkdir -p docs/flocking/v7/n64-large && cp study/v7-post-n64/$c-seed$s/scaling.csv docs/flocking/v7/n64-large/post-$c-seed$s.csv
  done
done
