#!/usr/bin/env bash
# The measurements behind docs/PERFORMANCE.md "Large groups", written to
# docs/performance/ (or $1): robot-steps/s against N = 4 … 65534, one batch
# per N (`bench --robots-per-batch`: small groups fill the lanes, a large
# one runs alone), random genotypes, slotted medium, on `grid` and `disc`:
#   large-cpu-{grid,disc}.{json,svg}  the CPU path, T = 1500, median of 3
#   large-gpu-disc.{json,svg}         the GPU path on lavapipe (or the adapter
#                                     WGPU_ADAPTER_NAME names), T = 100,
#                                     H_t over the earshot (`mean` and `max`
#                                     are O(N²) per step there)
#   disc-65534.txt                    16 trials of 1500 steps at N = 65534 on
#                                     disc, random genotypes (bench) and the
#                                     reproduction's evolved controller
#                                     (evaluate): wall time, peak memory
# With GPU_ALIGN_BASELINE=path/to/an/older/gpu-align, also the N = 4 rows of
# that binary and this one back to back, three rounds (n4-rounds.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs/performance}
G=${GPU_ALIGN:-target/release/gpu-align}
mkdir -p "$out"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
sizes=(--robots 4 64 1024 4096 16384 65534)

for layout in grid disc; do
    "$G" bench --backends cpu --layout "$layout" --medium slotted --robots-per-batch 32768 \
        "${sizes[@]}" --steps 1500 --repeats 3 --force \
        --json -o "$out/large-cpu-$layout.json" --plot "$out/large-cpu-$layout.svg"
done

earshot=$(mktemp --suffix .toml)
printf '[fitness]\npairs = "earshot"\n' > "$earshot"
WGPU_ADAPTER_NAME=${WGPU_ADAPTER_NAME:-llvmpipe} "$G" bench --backends gpu --config "$earshot" \
    --layout disc --medium slotted --robots-per-batch 16384 "${sizes[@]}" --steps 100 \
    --repeats 1 --force --json -o "$out/large-gpu-disc.json" --plot "$out/large-gpu-disc.svg"
rm -f "$earshot"

{
    "$G" bench --backends cpu --layout disc --medium slotted --groups 16 --robots 65534 \
        --steps 1500 --repeats 1
    /usr/bin/time -f "evolved controller: %e s wall, %M kB peak resident" "$G" evaluate \
        --backend cpu --genotype docs/reproduction/best-evolved.json --robots 65534 \
        --layout disc --trials 16 --steps 1500 | tail -1
} > "$out/disc-65534.txt" 2>&1

if [ -n "${GPU_ALIGN_BASELINE:-}" ]; then
    : > "$out/n4-rounds.txt"
    for round in 1 2 3; do
        for binary in "$GPU_ALIGN_BASELINE" "$G"; do
            echo "# round $round: $binary" >> "$out/n4-rounds.txt"
            "$binary" bench --backends cpu --groups 8192 --robots 4 --layout grid --steps 1500 \
                --repeats 3 >> "$out/n4-rounds.txt"
        done
    done
fi
echo "wrote $out/large-*.{json,svg} and $out/disc-65534.txt" >&2
