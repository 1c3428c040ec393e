#!/bin/bash
# Post-evaluates every pick of network-n16.toml's study (run into
# study/v7-network-n16), and the v6 paper's-channel pick it started two
# conditions from (best-flock-network.json, as "start"), at N = 16, 64
# and 256 on the grid and the disc, 50 trials of keys (2026, k), into
# study/v7-post-network-n16/CONDITION-seedS (each scaling.csv copied to
# docs/flocking/v7/network-n16/post-CONDITION-seedS.csv); then
#   python3 docs/flocking/v7/post-table.py docs/flocking/v7/network-n16 grid:16 grid:64 grid:256 disc:16 disc:64 disc:256
# prints FLOCKING.md's table. GPU_ALIGN names the binary (default gpu-align).
set -euo pipefail
bin=${GPU_ALIGN:-gpu-align}
out=docs/flocking/v7/network-n16
mkdir -p $out
post() {
  "$bin" scaling --genotype "$1" --config "$2" \
    --layouts grid,disc --robots 16,64,256 --trials 50 --seed 2026 --threads 1 --backend cpu \
    --out study/v7-post-network-n16/$3 --force
  cp study/v7-post-network-n16/$3/scaling.csv $out/post-$3.csv
}
post docs/flocking/best-flock-network.json docs/flocking/best-flock-network.toml start-seed0
for c in v6 range proximity both v6-from-pick both-from-pick; do
  for s in 1 2 3; do
    run=study/v7-network-n16/$c/seeds-1-3
    post $run/seed-$s/best-evolved.json $run/config.toml $c-seed$s
  done
done
