#!/bin/bash
# Which sense the evolved v7 flocks use, by taking it away at test time
# (docs/FLOCKING.md, "Which sense matters to the evolved flocks"; issue 48
# part 1): each pick on 50 trials of keys (2026, k) as evolved, with range
# sensing made binary (`--sensing binary`: every received signal reads 1,
# as v6's), and, where it has proximity sensors, with them blinded
# (`--proximity-m 1e-9 --proximity-noise-m 0`: a sensor lights only at a
# gap under a nanometre, so the eight inputs read 0), and with both.
# Each scaling.csv is copied to docs/flocking/v7/ablation/post-NAME.csv; then
#   python3 docs/flocking/v7/post-table.py docs/flocking/v7/ablation disc:1024 grid:1024
# prints the table. GPU_ALIGN names the binary (default gpu-align).
set -euo pipefail
bin=${GPU_ALIGN:-gpu-align}
out=docs/flocking/v7/ablation
mkdir -p $out
run() {
  local name=$1 genotype=$2 config=$3 layouts=$4 robots=$5
  shift 5
  "$bin" scaling --genotype "$genotype" --config "$config" "$@" \
    --layouts "$layouts" --robots "$robots" --trials 50 --seed 2026 --threads 1 --backend cpu \
    --out study/v7-ablation/$name --force
  cp study/v7-ablation/$name/scaling.csv $out/post-$name.csv
}
flock=docs/flocking/v7/cluster-n1024/flock.toml
blind=(--proximity-m 1e-9 --proximity-noise-m 0)
for pick in cluster-n1024 cluster-n1024-t4; do
  run $pick-range-seed1 docs/flocking/v7/$pick/best-evolved.json $flock disc,grid 1024
  run $pick-binary-seed1 docs/flocking/v7/$pick/best-evolved.json $flock disc,grid 1024 --sensing binary
done
network=(docs/flocking/best-flock-v7-network.json docs/flocking/best-flock-v7-network.toml grid,disc 16)
run network-both-seed0 "${network[@]}"
run network-binary-seed0 "${network[@]}" --sensing binary
run network-blind-seed0 "${network[@]}" "${blind[@]}"
run network-neither-seed0 "${network[@]}" --sensing binary "${blind[@]}"
