#!/usr/bin/env bash
# The measurements behind docs/PERFORMANCE.md, written to docs/performance/
# (or $1): the scaling of every backend and GPU thread layout against the
# group count (64 to 65536, N = 4) and against N (2 to 16, 8192 groups),
# as JSON and SVG from `gpu-align bench`. Trials are 300 steps: the cost
# of a step does not depend on T. With GPU_ALIGN_BASELINE=path/to/an/older
# gpu-align, also times that binary and this one back to back, three times,
# at 8192 groups, N = 4 (before-after.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs/performance}
G=${GPU_ALIGN:-target/release/gpu-align}
mkdir -p "$out"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
common=(--steps 300 --repeats 3 --force)

if [ -n "${GPU_ALIGN_BASELINE:-}" ]; then
    : > "$out/before-after.txt"
    for round in 1 2 3; do
        echo "# round $round: before ($GPU_ALIGN_BASELINE)" >> "$out/before-after.txt"
        "$GPU_ALIGN_BASELINE" bench --groups 8192 --steps 300 --repeats 3 >> "$out/before-after.txt"
        echo "# round $round: after ($G)" >> "$out/before-after.txt"
        "$G" bench --groups 8192 --steps 300 --repeats 3 >> "$out/before-after.txt"
    done
fi

"$G" bench "${common[@]}" --groups 64,256,1024,4096,16384,65536 --robots 4 \
    --json -o "$out/groups.json" --plot "$out/groups.svg"
"$G" bench "${common[@]}" --groups 8192 --robots 2,4,8,16 \
    --json -o "$out/robots.json" --plot "$out/robots.svg"
echo "wrote $out/groups.{json,svg} and $out/robots.{json,svg}" >&2

# The same rows as Markdown tables, for docs/PERFORMANCE.md.
python3 - "$out" <<'PY' > "$out/tables.md"
import json, sys
out = sys.argv[1]
for name, title in [("groups", "against the group count, N = 4"), ("robots", "against N, 8192 groups")]:
    rows = json.load(open(f"{out}/{name}.json"))
    print(f"Robot-steps/s {title}, T = {rows[0]['steps']} (median of {len(rows[0]['seconds'])}, [fastest, slowest]):\n")
    print("| backend | groups | N | median s | spread s | M robot-steps/s | × CPU |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for m in rows:
        ratio = f"{m['gpu_over_cpu']:.2f}" if m["gpu_over_cpu"] else ""
        print(f"| {m['adapter']} | {m['groups']} | {m['robots']} | {m['median_seconds']:.3f} | "
              f"{m['min_seconds']:.3f}–{m['max_seconds']:.3f} | {m['robot_steps_per_second'] / 1e6:.2f} | {ratio} |")
    print()
PY
