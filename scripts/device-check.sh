#!/usr/bin/env bash
# The real-GPU check of docs/PERFORMANCE.md, in two halves.
#
#   scripts/device-check.sh prepare   here: stripped copies of the release
#                                     binary and the test suite in .device/
#                                     (ignored by git), small enough to carry
#   scripts/device-check.sh run [OUT] there: the GPU cross-check tests, the
#                                     bench and the paper's protocol, JSON in OUT
#
# `run` needs only what `prepare` left and a Vulkan adapter. Where the
# Vulkan loader is missing it unpacks .gl/*.deb (see the device README), and
# it points VK_DRIVER_FILES at NVIDIA's ICD when that file exists. Sizes:
# GPU_ALIGN_PROTOCOL_GENERATIONS (default 1000) shortens the protocol for
# a smoke test on lavapipe.
set -euo pipefail
cd "$(dirname "$0")/.."

case "${1:-}" in
prepare)
    cargo build --release --bins --tests
    mkdir -p .device
    grep -qx '/.device/' .git/info/exclude 2>/dev/null || echo /.device/ >> .git/info/exclude
    suite=$(ls -t target/release/deps/suite-* | grep -v '\.d$' | head -1)
    strip -o .device/gpu-align target/release/gpu-align
    strip -o .device/suite "$suite"
    ls -la .device
    ;;
run)
    out=${2:-${OUT:-device-check}}
    mkdir -p "$out"
    if ! ldconfig -p | grep -q libvulkan && ls .gl/*.deb >/dev/null 2>&1; then
        for f in .gl/*.deb; do dpkg -x "$f" /; done
        ldconfig
    fi
    icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
    [ -f "$icd" ] && export VK_DRIVER_FILES=$icd
    export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
    G=$PWD/.device/gpu-align
    "$G" devices > "$out/devices.txt" 2>&1 || true
    cat "$out/devices.txt"

    # The cross-check tests of the GPU path (both thread layouts).
    start=$SECONDS
    if .device/suite gpu:: --test-threads 1 > "$out/tests.txt" 2>&1; then tests=passed; else tests=failed; fi
    tail -3 "$out/tests.txt"
    echo "gpu tests: $tests in $((SECONDS - start)) s"

    # CPU against GPU trial by trial, with the exact SPIR-V and without it
    # (wgpu's own compilation): an evolved genotype, N = 6, slotted, 200
    # trials each of seeds 11 and 12.
    for exact in on off; do
        for s in 11 12; do
            e=(evaluate --genotype examples/evolved.json --robots 6 --trials 200 --seed "$s" --json)
            "$G" "${e[@]}" --backend cpu > "$out/cpu-$s.json"
            "$G" "${e[@]}" --backend gpu --gpu-exact "$exact" > "$out/gpu-$s-exact-$exact.json"
            python3 scripts/agreement.py "$out/cpu-$s.json" "$out/gpu-$s-exact-$exact.json" \
                "seed $s, --gpu-exact $exact" | tee -a "$out/agreement.txt"
        done
    done

    # Throughput of both layouts against the CPU path, each with the exact
    # shaders and without (bench measures both), same run; then what
    # exactness costs: the fused rows' robot-steps/s over the exact ones'.
    "$G" bench --groups 640,8192,65536 --steps 300 --repeats 5 --json -o "$out/bench.json" --force
    python3 - "$out/bench.json" <<'PY' | tee "$out/exact-cost.txt"
import json, sys
for m in json.load(open(sys.argv[1])):
    if m.get("fused_over_exact"):
        print(f"N = {m['robots']}, {m['groups']} groups, {m['layout'] or 'default'} layout: "
              f"fused {m['robot_steps_per_second'] / 1e6:.1f} M/s, {m['fused_over_exact']:.2f}x the exact shaders")
PY
    "$G" bench --groups 8192 --robots 2,4,8,16 --steps 300 --repeats 3 --json -o "$out/bench-robots.json" --force
    "$G" bench --groups 1024 --robots 32,64,128,256,512,1024 --steps 100 --repeats 3 --json -o "$out/bench-large.json" --force
    # Large groups: the workgroup and swarm layouts, one batch of ~1M robots per N, on disc
    # (H_t over the earshot: max and mean are O(N²) per step), and one group of 65534 alone.
    printf '[fitness]\npairs = "earshot"\n' > "$out/earshot.toml"
    "$G" bench --config "$out/earshot.toml" --layout disc --robots-per-batch 1048576 \
        --robots 64,1024,4096,16384,65534 --steps 100 --repeats 3 --json -o "$out/bench-swarm.json" --force
    "$G" bench --config "$out/earshot.toml" --layout disc --groups 1 --robots 65534 \
        --gpu-layouts swarm --steps 300 --repeats 3 --json -o "$out/bench-swarm-one.json" --force
    # Robots that drive (SPEC §10) against spin, both backends: N = 4 on the
    # groups layout, 1024 and 65534 on the swarm layout, random genotypes
    # on the disc, then the dense flock of docs/flocking (1024 on the grid,
    # 65534 on the disc).
    "$G" bench --motions spin,drive --robots 4 --groups 8192 --gpu-layouts groups \
        --steps 300 --repeats 3 --json -o "$out/bench-drive-groups.json" --force
    "$G" bench --motions spin,drive --layout disc --robots 1024,65534 --robots-per-batch 65534 \
        --gpu-layouts swarm --steps 100 --repeats 3 --json -o "$out/bench-drive-swarm.json" --force
    f=docs/flocking/best-flock-heading
    for n in "1024 grid" "65534 disc"; do
        set -- $n
        "$G" bench --genotype "$f.json" --config "$f.toml" --robots "$1" --layout "$2" \
            --robots-per-batch "$1" --gpu-layouts swarm --steps 300 --repeats 3 \
            --json -o "$out/bench-drive-flock-$1.json" --force
    done
    # The swarm layout against the CPU path, trial by trial, past a workgroup.
    e=(evaluate --genotype examples/evolved.json --robots 4096 --layout disc --trials 16 --seed 13 --json)
    "$G" "${e[@]}" --backend cpu > "$out/cpu-swarm.json"
    "$G" "${e[@]}" --backend gpu > "$out/gpu-swarm.json"
    python3 scripts/agreement.py "$out/cpu-swarm.json" "$out/gpu-swarm.json" "swarm, N = 4096 disc" \
        | tee -a "$out/agreement.txt"

    # The paper's protocol: 10 runs of 80 genotypes × 8 trials, all in one batch per generation.
    gens=${GPU_ALIGN_PROTOCOL_GENERATIONS:-1000}
    rm -rf "$out/protocol"
    start=$SECONDS
    "$G" evolve --runs 10 --generations "$gens" --backend gpu --quiet --out "$out/protocol"
    wall=$((SECONDS - start))
    # Evaluation time: the batch's seconds, the same in every run's fitness.csv.
    evaluation=$(awk -F, 'NR > 1 { s += $6 } END { printf "%.3f", s }' "$out/protocol/seed-1/fitness.csv")
    cat > "$out/summary.json" <<JSON
{"gpu_tests": "$tests", "protocol_generations": $gens, "protocol_wall_seconds": $wall, "protocol_evaluation_seconds": $evaluation}
JSON
    rm -f "$out"/protocol/checkpoint.bin "$out"/protocol/seed-*/checkpoint.bin
    cat "$out/summary.json"
    ;;
*)
    echo "usage: $0 prepare | run [OUT]" >&2
    exit 2
    ;;
esac
