#!/usr/bin/env bash
# Compares `evaluate --json` of two gpu-align binaries, OLD and NEW, on the
# CPU path over N = 9, 50, 200, 1000, every layout and medium, and the
# fitness options max, earshot, mean and order (mean and the non-slotted
# media skipped from N = 200): a change that must keep every result
# bit for bit. Prints each difference and a count.
#   scripts/compare-builds.sh OLD NEW
set -uo pipefail
cd "$(dirname "$0")/.."
old=$1; new=$2; fails=0; runs=0
dir=$(mktemp -d)
for n in 9 50 200 1000; do
 for layout in ring grid line disc; do
  for medium in ideal half-duplex slotted; do
   for fit in max earshot mean order; do
    [ $n -eq 1000 ] && [ $fit = mean ] && continue
    [ $n -ge 200 ] && [ $medium != slotted ] && [ $fit != max ] && continue
    cfg=$dir/$fit.toml
    case $fit in
      max) printf '' > $cfg;;
      earshot) printf '[fitness]\npairs = "earshot"\n' > $cfg;;
      mean) printf '[fitness]\npairs = "mean"\n' > $cfg;;
      order) printf '[fitness]\nmeasure = "order"\n' > $cfg;;
    esac
    t=4; steps=200; [ $n -ge 200 ] && t=2
    args="evaluate --genotype examples/evolved.json --config $cfg --robots $n --layout $layout --medium $medium --trials $t --steps $steps --json --backend cpu"
    a=$($old $args 2>&1); b=$($new $args 2>&1)
    runs=$((runs+1))
    if [ "$a" != "$b" ]; then fails=$((fails+1)); echo "DIFF N=$n $layout $medium $fit"; echo "$a" | head -3; echo "$b" | head -3; fi
   done
  done
 done
done
echo "$runs comparisons, $fails differ"
rm -rf "$dir"
[ "$fails" -eq 0 ]
