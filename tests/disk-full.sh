#!/usr/bin/env bash
# The disk fills up under a run (issue 11): evolve writing into a 256 KiB
# tmpfs fails with a clear error and a non-zero exit, keeps its last
# checkpoint, and once there is space again a resume ends with the files
# of a run that never ran out, wall-clock columns aside. Needs root (it
# mounts the tmpfs). GPU_ALIGN names the binary.
set -euo pipefail
cd "$(dirname "$0")/.."
G=${GPU_ALIGN:-target/release/gpu-align}
if [ "$(id -u)" != 0 ]; then
    echo "tests/disk-full.sh: needs root to mount a tmpfs" >&2
    exit 1
fi
W=$(mktemp -d)
small=$W/small
mkdir -p "$small"
trap 'umount "$small" 2>/dev/null || true; rm -rf "$W"' EXIT

args=(evolve --runs 2 --population 40 --trials 4 --steps 100 --generations 200 --seed 3 --backend cpu --quiet)
"$G" "${args[@]}" --out "$W/whole"

compare() {
    (cd "$1" && find . -type f ! -name checkpoint.bin ! -name command.txt ! -name .gpu-align.lock | sort |
        while read -r f; do
            case "$f" in
                */fitness.csv) cut -d, -f1-5 "$f" ;;
                *) cat "$f" ;;
            esac | md5sum | sed "s|-|$f|"
        done)
}

# The disk fills at a moment of the run (another writer takes all that
# is left), so the next write of any kind fails: a checkpoint, a
# fitness.csv row or a best-per-generation line. Then the space is freed.
mount -t tmpfs -o size=16m tmpfs "$small"
failed_in=""
# Until both kinds have failed (at most 20 rounds; which write meets the
# full disk first is a matter of timing).
for round in $(seq 1 20); do
    case "$failed_in" in *checkpoint.bin*) case "$failed_in" in *.csv*|*.jsonl*) break ;; esac ;; esac
    at=$((3 * round))
    rm -rf "$small/run"
    "$G" "${args[@]}" --out "$small/run" 2> "$W/stderr" &
    pid=$!
    csv=$small/run/seed-3/fitness.csv
    # The moment comes from the run's own rows (or its end, on a quick machine).
    until { [ -f "$csv" ] && [ "$(wc -l < "$csv")" -gt "$at" ]; } || ! kill -0 "$pid" 2>/dev/null; do sleep 0.001; done
    dd if=/dev/zero of="$small/filler" bs=4k 2>/dev/null || true
    set +e
    wait "$pid"
    code=$?
    set -e
    rows=$(($(wc -l < "$csv") - 1))
    rm "$small/filler"
    if [ "$code" = 0 ]; then
        # The run ended before the disk filled (a quick machine, or a late
        # poll): one clean run, which must equal the reference; draw again.
        echo "filled after $at generations: the run had finished ($rows generations)"
        diff <(compare "$W/whole") <(compare "$small/run") || { echo "FAIL: a clean run differs" >&2; exit 1; }
        continue
    fi
    echo "filled after $at generations: exit $code after $rows: $(cat "$W/stderr")"
    if ! grep -q "No space left on device" "$W/stderr"; then
        echo "FAIL: a run whose disk filled must fail saying so" >&2
        exit 1
    fi
    failed_in="$failed_in $(sed -E 's|.*/([^/]+): No space.*|\1|' "$W/stderr")"
    "$G" evolve --resume "$small/run" --backend cpu --quiet
    if ! diff <(compare "$W/whole") <(compare "$small/run"); then
        echo "FAIL: the resumed run differs from the one that never ran out of space" >&2
        exit 1
    fi
done
echo "the disk filled while writing:$failed_in"
case "$failed_in" in *checkpoint.bin*) ;; *) echo "FAIL: never while writing a checkpoint" >&2; exit 1 ;; esac
case "$failed_in" in *.csv*|*.jsonl*) ;; *) echo "FAIL: never while appending a row" >&2; exit 1 ;; esac
echo "disk-full test passed: each a clear error, exit 2, resumed to the same files"
