#!/bin/bash
# Post-evaluates every pick of network-cluster-n16.toml's study (run into
# study/v7-network-cluster-n16), and part 3's pick both conditions started from (as
# "start"), at N = 16 and 64 on the grid and the disc, 50 trials of
# keys (2026, k), all under the flock condition's config (measure = flock,
# so F_e is comparable; C, K and Φ stand beside it), into
# study/v7-post-network-cluster-n16/CONDITION-seedS (each scaling.csv copied to
# docs/flocking/v7/network-cluster-n16/post-CONDITION-seedS.csv); then
#   python3 docs/flocking/v7/post-table.py docs/flocking/v7/network-cluster-n16 grid:16 grid:64 disc:16 disc:64
#   python3 docs/flocking/v7/k-and-c.py --by-condition docs/flocking/v7/network-cluster-n16
# print FLOCKING.md's tables. GPU_ALIGN names the binary (default gpu-align).
set -euo pipefail
bin=${GPU_ALIGN:-gpu-align}
out=docs/flocking/v7/network-cluster-n16
config=study/v7-network-cluster-n16/flock/seeds-1-3/config.toml
mkdir -p $out
post() {
  "$bin" scaling --genotype "$1" --config $config \
    --layouts grid,disc --robots 16,64 --trials 50 --seed 2026 --threads 1 --backend cpu \
    --out study/v7-post-network-cluster-n16/$2 --force
  cp study/v7-post-network-cluster-n16/$2/scaling.csv $out/post-$2.csv
}
post docs/flocking/best-flock-v7-network.json start-seed0
for c in flock flock-cluster; do
  for s in 1 2 3; do
    post study/v7-network-cluster-n16/$c/seeds-1-3/seed-$s/best-evolved.json $c-seed$s
  done
done
