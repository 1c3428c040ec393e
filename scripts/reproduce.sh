#!/usr/bin/env bash
# The reproduction study of docs/REPRODUCTION.md, step by step. Every step
# resumes or skips what is done, so the script can be run again after an
# interruption. Usage: scripts/reproduce.sh [WORK_DIR [STEP…]]  (default:
# study/, all steps: paper analysis variants compare summarise)
#
# GPU_ALIGN names the binary (default: target/release/gpu-align);
# BACKEND is passed as --backend (default: auto).
set -euo pipefail
cd "$(dirname "$0")/.."
W=${1:-study}
shift || true
STEPS=${*:-paper analysis variants compare summarise}
want() { [[ " $STEPS " == *" $1 "* ]]; }
G=${GPU_ALIGN:-target/release/gpu-align}
B=${BACKEND:-auto}
mkdir -p "$W"
step() { echo "== $(date -u +%H:%M:%S) $*" >&2; }
timed() { local start=$SECONDS; "$@"; echo "   $((SECONDS - start)) s" >&2; }

evolve() { # DIR, then extra flags
    local dir=$1; shift
    if [ -f "$W/$dir/checkpoint.bin" ]; then
        timed "$G" evolve --resume "$W/$dir" --backend "$B" --log-every 100
    else
        timed "$G" evolve --seed 1 --out "$W/$dir" --backend "$B" --log-every 100 "$@"
    fi
}

# 1. The paper's protocol: 10 runs × 1000 generations of 80 genotypes × 8 trials, N = 4, slotted medium,
#    then every generation's best on 1000 fresh trials (SPEC §8).
if want paper; then
    step "evolve: paper"
    evolve paper --runs 10
    step "post-evaluate: paper"
    timed "$G" post-evaluate "$W/paper" --trials 1000 --backend "$B"
fi

# 3. The best evolved genotype: polarisation for N = 3, 4, 6 over 30 trials (Figs. 5–7),
#    the communication analysis for N = 2 (Fig. 8), a replay, and the message ablation.
best="$W/paper/best-evolved.json"
A="$W/analysis"
mkdir -p "$A"
if want analysis; then
step "polarisation"
timed "$G" polarisation --genotype "$best" --robots 3,4,6 --trials 30 --seed 2026 \
    --out "$A/polarisation" --backend "$B" --force | tee "$A/polarisation.txt"
step "communication (N = 2)"
"$G" trace --genotype "$best" --robots 2 --seed 2026 --trial 0 --backend "$B" --force \
    -o "$A/trace-n2.csv" --plot "$A/fig8-n2.svg" 2> >(tee "$A/trace-n2.txt" >&2)
"$G" trace --genotype "$best" --robots 4 --seed 2026 --trial 0 --backend "$B" --force \
    -o "$A/trace-n4.csv" --plot "$A/fig8-n4.svg" 2> >(tee "$A/trace-n4.txt" >&2)
"$G" replay --genotype "$best" --robots 4 --seed 2026 --trial 0 --every 5 --backend "$B" \
    --force -o "$A/replay-n4.svg"
# Messages ablated: the weights from the three message neurons (genes 56..=76) set to
# 0 (gene 0.5), then both genotypes on the same 1000 post-evaluation trials, N = 2, 4, 6.
python3 - "$best" "$A/ablated.json" <<'EOF'
import json, sys
g = json.load(open(sys.argv[1]))
genes = g["genes"]
for i in range(56, 77):
    genes[i] = 0.5
json.dump({"genes": genes, "seed": g["seed"]}, open(sys.argv[2], "w"))
EOF
seed=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['seed'] ^ 0x9E3779B9)" "$best")
for n in 2 4 6; do
    for which in "$best" "$A/ablated.json"; do
        "$G" evaluate --genotype "$which" --robots $n --seed "$seed" --trials 1000 --json \
            --backend "$B" > "$A/ablation-n$n-$(basename "$which" .json).json"
    done
done
# Message content ablated instead: every received message read as one constant
# (channel.received_message), the pathway and its drive left in place.
for m in 0 6; do
    printf '[channel]\nreceived_message = %d\n' $m > "$A/received-$m.toml"
    for n in 2 4 6; do
        "$G" evaluate --genotype "$best" --robots $n --config "$A/received-$m.toml" --seed "$seed" \
            --trials 1000 --json --backend "$B" > "$A/content-n$n-m$m.json"
    done
done
# What the medium does to the same controller: N = 4 and 6 under each medium, same 1000 trials.
for n in 4 6; do
    for m in slotted half-duplex ideal; do
        "$G" evaluate --genotype "$best" --robots $n --medium $m --seed "$seed" --trials 1000 \
            --json --backend "$B" > "$A/medium-n$n-$m.json"
    done
done
fi

# 4. Variants, VARIANT_RUNS seeds each (default 10): the medium, and how pairs combine into H_t.
if want variants; then
    printf '[fitness]\npairs = "mean"\n' > "$W/pairs-mean.toml"
    step "evolve: variants"
    R=${VARIANT_RUNS:-10}
    evolve ideal --runs "$R" --medium ideal
    evolve half-duplex --runs "$R" --medium half-duplex
    evolve pairs-mean --runs "$R" --config "$W/pairs-mean.toml"
    for v in ideal half-duplex pairs-mean; do
        step "post-evaluate: $v (every 10th generation)"
        timed "$G" post-evaluate "$W/$v" --trials 1000 --every 10 --backend "$B"
    done
    # The paper's runs post-evaluated like the variants (every 10th generation), so that
    # every condition picks its best evolved genotype among as many candidates.
    step "post-evaluate: paper-every10"
    if [ ! -f "$W/paper-every10/post-progress.json" ]; then
        mkdir -p "$W/paper-every10"
        cp "$W"/paper/{config.toml,command.txt,checkpoint.bin} "$W/paper-every10/"
        for s in $(seq 1 10); do
            mkdir -p "$W/paper-every10/seed-$s"
            cp "$W"/paper/seed-$s/{fitness.csv,best-per-generation.jsonl,best.json} "$W/paper-every10/seed-$s/"
        done
    fi
    timed "$G" post-evaluate "$W/paper-every10" --trials 1000 --every 10 --backend "$B"
fi

# 5. The comparisons: each condition on its own post-evaluation, and every
#    best evolved genotype re-evaluated under the paper's condition (slotted, max).
if want compare; then
step "compare"
"$G" compare "$W/paper-every10" "$W/ideal" "$W/half-duplex" "$W/pairs-mean" \
    --csv "$A/compare-own.csv" --force | tee "$A/compare-own.md"
"$G" compare "$W/paper-every10" "$W/ideal" "$W/half-duplex" "$W/pairs-mean" --reevaluate 1000 \
    --backend "$B" --csv "$A/compare-slotted-max.csv" --force | tee "$A/compare-slotted-max.md"
for n in 6; do
    "$G" compare "$W/paper-every10" "$W/ideal" "$W/half-duplex" "$W/pairs-mean" --reevaluate 1000 \
        --robots $n --backend "$B" --csv "$A/compare-slotted-max-n$n.csv" --force \
        | tee "$A/compare-slotted-max-n$n.md"
done
fi

# 6. The small files the report needs, into docs/reproduction/.
if want summarise; then
    step "summarise"
    python3 scripts/summarise.py "$W" docs/reproduction
fi
