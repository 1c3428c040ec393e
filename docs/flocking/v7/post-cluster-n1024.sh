#!/bin/bash
# Post-evaluates cluster-n1024.toml's pick (run into study/v7-cluster-n1024),
# cluster-n1024-t4.toml's (study/v7-cluster-n1024-t4, as "t4-flock-cluster")
# and the pick they started from (part 2's, docs/flocking/best-flock-v7-heading.json,
# as "start"), at N = 256 and 1024 on the disc and the grid, 50 trials of
# keys (2026, k), all under measure = flock (so F_e
# is comparable with FLOCKING.md's other tables; C, K and Φ stand beside
# it), into study/v7-post-cluster-n1024/NAME (each scaling.csv copied to
# docs/flocking/v7/cluster-n1024/post-NAME.csv); then
#   python3 docs/flocking/v7/post-table.py docs/flocking/v7/cluster-n1024 disc:256 disc:1024 grid:256 grid:1024
#   python3 docs/flocking/v7/k-and-c.py --by-condition docs/flocking/v7/cluster-n1024
# print FLOCKING.md's tables. GPU_ALIGN names the binary (default gpu-align).
set -euo pipefail
bin=${GPU_ALIGN:-gpu-align}
out=docs/flocking/v7/cluster-n1024
config=docs/flocking/v7/cluster-n1024/flock.toml
mkdir -p $out
post() {
  "$bin" scaling --genotype "$1" --config $config \
    --layouts disc,grid --robots 256,1024 --trials 50 --seed 2026 --threads 1 --backend cpu \
    --out study/v7-post-cluster-n1024/$2 --force
  cp study/v7-post-cluster-n1024/$2/scaling.csv $out/post-$2.csv
}
post docs/flocking/best-flock-v7-heading.json start-seed0
post study/v7-cluster-n1024/flock-cluster/seeds-1-1/best-evolved.json flock-cluster-seed1
post study/v7-cluster-n1024-t4/flock-cluster/seeds-1-1/best-evolved.json t4-flock-cluster-seed1
