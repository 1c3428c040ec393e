#!/bin/bash
# PERFORMANCE.md "The dense flock's channel (issue 46, second measurements)":
# each row for a binary BEFORE and one NEW, in turn, on AVX-512 then AVX2.
#   BEFORE=/path/to/gpu-align-9cc8d71 NEW=target/release/gpu-align bash docs/performance/dense-flock-rates.sh
B=${BEFORE:?the binary to compare against}; N=${NEW:-target/release/gpu-align}
r() {
  for which in before after; do
    b=$B; [ $which = after ] && b=$N
    echo "## $which $SIMD $*"
    GPU_ALIGN_SIMD=$SIMD $b bench --backends cpu "$@" 2>&1 | grep -E "M robot-steps/s" | sed 's/  */ /g'
  done
}
# LEVELS: the vector widths to run (a CPU without AVX-512: LEVELS=avx2).
for SIMD in ${LEVELS:-avx512 avx2}; do
export SIMD
r --threads 1 --genotype docs/flocking/best-flock-heading.json --config docs/flocking/best-flock-heading.toml --robots 1024 --layout grid --robots-per-batch 1024 --steps 300 --repeats 3 --motions drive
r --threads 1 --genotype docs/flocking/v7/cluster-n1024/best-evolved.json --config docs/flocking/v7/cluster-n1024/flock.toml --robots 1024 --layout grid --groups 4 --repeats 5 --motions drive
r --threads 1 --genotype docs/flocking/v7/cluster-n1024/best-evolved.json --config docs/flocking/v7/cluster-n1024/flock.toml --robots 1024 --layout disc --groups 4 --repeats 5 --motions drive
r --threads 1 --genotype docs/flocking/best-flock-heading.json --config docs/flocking/best-flock-heading.toml --robots 65534 --layout disc --robots-per-batch 65534 --steps 30 --repeats 1 --motions drive
r --threads 1 --robots 1024 4096 --robots-per-batch 4096 --layout disc --steps 60 --motions spin,drive
r --threads 1 --robots 65534 --robots-per-batch 65534 --layout disc --steps 20 --repeats 1 --motions spin,drive
r --threads 2 --genotype docs/flocking/best-flock-heading.json --config docs/flocking/best-flock-heading.toml --robots 64 --groups 80 --steps 1500 --motions drive
r --threads 2 --robots 4 --groups 8192 --motions spin,drive --repeats 3
r --threads 1 --groups 8192 --repeats 5
done
