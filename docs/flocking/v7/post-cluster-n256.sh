#!/bin/bash
# Post-evaluates every pick of cluster-n256.toml's study (run into
# study/v7-cluster-n256), and the v6 pick both conditions started from (as
# "start"), at N = 256 and 1024 on the disc and the grid, 50 trials of
# keys (2026, k), all under the flock condition's config (measure = flock,
# so F_e is comparable; C, K and Φ stand beside it), into
# study/v7-post-cluster-n256/CONDITION-seedS (each scaling.csv copied to
# docs/flocking/v7/cluster-n256/post-CONDITION-seedS.csv); then
#   python3 docs/flocking/v7/post-table.py docs/flocking/v7/cluster-n256 disc:256 disc:1024 grid:256 grid:1024
#   python3 docs/flocking/v7/k-and-c.py --by-condition docs/flocking/v7/cluster-n256
# print FLOCKING.md's tables. GPU_ALIGN names the binary (default gpu-align).
set -euo pipefail
bin=${GPU_ALIGN:-gpu-align}
out=docs/flocking/v7/cluster-n256
config=study/v7-cluster-n256/flock/seeds-1-2/config.toml
mkdir -p $out
post() {
  "$bin" scaling --genotype "$1" --config $config \
    --layouts disc,grid --robots 256,1024 --trials 50 --seed 2026 --threads 1 --backend cpu \
    --out study/v7-post-cluster-n256/$2 --force
  cp study/v7-post-cluster-n256/$2/scaling.csv $out/post-$2.csv
}
post docs/flocking/best-flock-heading.json start-seed0
for c in flock flock-cluster; do
  for s in 1 2; do
    post study/v7-cluster-n256/$c/seeds-1-2/seed-$s/best-evolved.json $c-seed$s
  done
done
