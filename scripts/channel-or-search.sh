#!/usr/bin/env bash
# What limits alignment in large swarms, the channel or the search?
# docs/SCALING.md, "The channel or the search": heading messages (SPEC v5)
# against the paper's channel. Every step skips what is done, so the
# script can be run again after an interruption.
# Usage: scripts/channel-or-search.sh [WORK_DIR [GENERATIONS]]
#   (default: study/, the paper's 1000 generations for the N = 4 protocol)
#
# GPU_ALIGN names the binary (default: target/release/gpu-align);
# BACKEND is passed as --backend (default: auto).
set -euo pipefail
cd "$(dirname "$0")/.."
W=${1:-study}
GENERATIONS=${2:-1000}
G=${GPU_ALIGN:-target/release/gpu-align}
B=${BACKEND:-auto}
mkdir -p "$W"
step() { echo "== $(date -u +%H:%M:%S) $*" >&2; }
sizes="4 16 32 64 256 1024 4096 16384"
# Every score is R averaged over the second half of 1500-step trials.
order=docs/scaling/order.toml

# 1. The paper's protocol at N = 4 with heading messages: 5 seeds, every
# 10th generation's best post-evaluated on 500 trials.
step "heading messages, N = 4"
if [ -f "$W/heading-n4/checkpoint.bin" ]; then
    "$G" evolve --resume "$W/heading-n4" --backend "$B" --log-every 50
else
    "$G" evolve --runs 5 --seed 1 --robots 4 --message heading --generations "$GENERATIONS" \
        --backend "$B" --log-every 50 --out "$W/heading-n4"
fi
[ -f "$W/heading-n4/best-evolved.json" ] ||
    "$G" post-evaluate "$W/heading-n4" --trials 500 --every 10 --backend "$B"
best=$W/heading-n4/best-evolved.json

# 2. Its best on both layouts up to N = 65534 (4 trials, 2 at 65534), and how far alignment reaches at N = 1024.
step "scaling"
[ -d "$W/scaling-heading" ] ||
    "$G" scaling --genotype "$best" --config "$order" --message heading --layouts disc grid --robots $sizes \
        --trials 4 --seed 2026 --backend "$B" --out "$W/scaling-heading"
[ -d "$W/scaling-heading-65534" ] ||
    "$G" scaling --genotype "$best" --config "$order" --message heading --layouts disc grid --robots 65534 \
        --trials 2 --seed 2026 --backend "$B" --out "$W/scaling-heading-65534"
[ -d "$W/correlation-heading" ] ||
    "$G" correlation --genotype "$best" --message heading --robots 1024 --layout grid \
        --trials 4 --seed 2026 --max-m 2.0 --backend "$B" --out "$W/correlation-heading"

# 3. How much information it takes: the same controller under compass
# noise, and controllers evolved at that noise (N = 4, one seed).
step "compass noise"
for a in 0 45 90 135 180; do
    [ -d "$W/noise/$a" ] ||
        "$G" scaling --genotype "$best" --config "$order" --message heading --heading-noise "$a" --layouts disc grid \
            --robots 256 4096 --trials 4 --seed 2026 --backend "$B" --out "$W/noise/$a"
done
for a in 45 90 180; do
    run=$W/evolved-noise/$a
    [ -f "$run/fitness.csv" ] ||
        "$G" evolve --robots 4 --message heading --heading-noise "$a" --generations 150 --seed 1 \
            --backend "$B" --quiet --out "$run"
    [ -f "$run/best-evolved.json" ] ||
        "$G" post-evaluate "$run" --trials 200 --every 10 --backend "$B" --quiet
    [ -d "$run/scaling" ] ||
        "$G" scaling --genotype "$run/best-evolved.json" --config "$order" --message heading --heading-noise "$a" \
            --layouts disc grid --robots 4 256 4096 --trials 4 --seed 2026 --backend "$B" \
            --out "$run/scaling"
done

# 4. Search at scale: both channels, both layouts, 80 and 1024 genotypes.
step "search"
"$G" study plan docs/scaling/search.toml
"$G" study run docs/scaling/search.toml --out "$W/search" --seeds-per-task 1

# 5. A curriculum to N = 256 that advances on the elite's mean R.
step "curriculum"
"$G" study plan docs/scaling/curriculum-heading.toml
"$G" study run docs/scaling/curriculum-heading.toml --out "$W/curriculum-heading"

# A run's pick on its own layout and channel (the run's config.toml):
# score RUN OUT TRIALS SIZES...
score() {
    local run=$1 out=$2 trials=$3 layout
    shift 3
    layout=$(sed -n 's/^layout = "\(.*\)"$/\1/p' "$run/config.toml")
    [ -d "$out" ] ||
        "$G" scaling --genotype "$run/best-evolved.json" --config "$run/config.toml" --layouts "$layout" \
            --robots "$@" --trials "$trials" --seed 2026 --backend "$B" --out "$out"
}

# 6. Each study's picks: N = 32, 256 and 4096 (4 trials), and 65534 (2
# trials) where R at 4096 is above twice random (0.028).
step "picks"
for study in "$W/search" "$W/curriculum-heading"; do
    for run in "$study"/*/seeds-*; do
        [ -f "$run/best-evolved.json" ] || continue
        out=$W/picks/$(basename "$(dirname "$run")")/$(basename "$run")
        score "$run" "$out" 4 32 256 4096
        r=$(awk -F, '$2 == 4096 {print $4}' "$out/scaling.csv")
        if awk -v r="$r" 'BEGIN {exit !(r > 0.028)}'; then
            score "$run" "$out-65534" 2 65534
        fi
    done
    scripts/collect-picks.py "$study" "$W/picks" > "$study/picks.csv"
done

# 7. Evolution at the sizes where alignment stalls in 1500 steps: a
# curriculum with heading messages to N = 4096; its picks at 32 to 4096 (4
# trials) and 65534 (2 trials).
step "curriculum to 4096"
"$G" study plan docs/scaling/curriculum-large.toml
"$G" study run docs/scaling/curriculum-large.toml --out "$W/curriculum-large"
for run in "$W"/curriculum-large/*/seeds-*; do
    out=$W/picks-large/$(basename "$(dirname "$run")")/$(basename "$run")
    score "$run" "$out" 4 32 256 1024 4096
    score "$run" "$out-65534" 2 65534
done
scripts/collect-picks.py "$W/curriculum-large" "$W/picks-large" > "$W/curriculum-large/picks.csv"

# 8. Frozen or slow? The curriculum-to-256 pick in trials far longer than
# 1500 steps: the order parameter every 100 s (the correlation's `order`
# column, its rows at the first distance bin), gathered as
# docs/scaling/long-trials.csv. Each: layout, robots, steps, trials.
step "long trials"
long_runs=("grid 256 24000 4" "grid 1024 24000 4" "grid 4096 24000 4" "grid 16384 48000 2"
    "grid 65534 24000 1" "disc 256 24000 4" "disc 1024 24000 4" "disc 4096 24000 4")
for spec in "${long_runs[@]}"; do
    read -r layout n steps trials <<< "$spec"
    [ -d "$W/long/$layout-$n" ] ||
        "$G" correlation --genotype docs/scaling/curriculum-heading/heading-grid.json --config docs/scaling/best-heading.toml \
            --layout "$layout" --robots "$n" --steps "$steps" --trials "$trials" --seed 2026 --every-s 100 --max-m 0.15 \
            --backend "$B" --out "$W/long/$layout-$n"
done
{
    echo "layout,robots,trials,time_s,order"
    for spec in "${long_runs[@]}"; do
        read -r layout n steps trials <<< "$spec"
        awk -F, -v l="$layout" -v n="$n" -v t="$trials" 'NR > 1 && $2 == 0 {print l "," n "," t "," $1 "," $6}' \
            "$W/long/$layout-$n/correlation.csv"
    done
} > "$W/long-trials.csv"
