#!/usr/bin/env bash
# `gpu-align report` in a real browser: makes a small run (2 seeds,
# post-evaluated, with polarisation), a small study and a scaling sweep,
# writes their reports and players of N = 4 and N = 1024, opens each in
# headless Chromium and checks from the page itself, after it has
# rendered: it finished (data-status="ready"), no error reached the page
# or the console, every chart drew every series it has, and the player,
# started by #autoplay, moved past its first frame. Saves a screenshot of
# each page under target/report-browser/ to look at. Installs chromium if
# missing (needs root then).
# Usage: tests/report-browser.sh [path/to/gpu-align]
set -euo pipefail
cd "$(dirname "$0")/.."
G=$(realpath "${1:-target/release/gpu-align}")
W=$(mktemp -d /tmp/gpu-align-report.XXXXXX)
SHOTS=target/report-browser
mkdir -p "$SHOTS"
say() { echo "report test: $*" >&2; }
fail() { say "FAIL: $*"; exit 1; }

if ! command -v chromium >/dev/null; then
    say "installing chromium"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq chromium >/dev/null
fi
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"

# A small run: 2 seeds × 6 generations, post-evaluated, the best's polarisation.
"$G" evolve --runs 2 --generations 6 --population 12 --trials 2 --backend cpu \
    --out "$W/run" --quiet
"$G" post-evaluate "$W/run" --trials 20 --backend cpu >/dev/null 2>&1
"$G" polarisation --genotype "$W/run/best-evolved.json" --robots 3,4 --trials 3 \
    --out "$W/run/polarisation" --backend cpu >/dev/null 2>&1
"$G" report "$W/run" --backend cpu
"$G" report "$W/run" --robots 1024 --layout disc -o "$W/n1024.html" --backend cpu

# A small study: 2 conditions × 2 seeds.
cat > "$W/study.toml" <<'EOF'
name = "tiny"
seeds = [1, 2]
generations = 3
post_trials = 10
[base.ga]
population = 10
[base.fitness]
trials = 2
[[conditions]]
label = "slotted"
[[conditions]]
label = "ideal"
overrides = { "channel.medium" = "ideal" }
[analyses]
polarisation = { robots = [3, 4], trials = 3, seed = 7 }
EOF
"$G" study run "$W/study.toml" --out "$W/study" --backend cpu >/dev/null 2>&1
"$G" study collect "$W/study" >/dev/null
"$G" report "$W/study" --backend cpu

# A scaling sweep, played with the run's best.
"$G" scaling --genotype "$W/run/best-evolved.json" --robots 2,4,8 --layouts ring,grid \
    --trials 3 --out "$W/scaling" --backend cpu >/dev/null 2>&1
"$G" report "$W/scaling" --genotype "$W/run/best-evolved.json" --backend cpu

# A page no one should mistake for a report is not replaced without --force.
echo "<html>mine</html>" > "$W/mine.html"
if "$G" report "$W/run" -o "$W/mine.html" --no-player 2>/dev/null; then
    fail "report replaced a page that is not a report"
fi
grep -q mine "$W/mine.html" || fail "report changed a page that is not a report"

browse() { # page, what to pass, log file[, window width]
    timeout 120 chromium --headless --no-sandbox --disable-gpu --no-first-run \
        --enable-logging=stderr --v=0 --window-size="${4:-1280}",2400 \
        --virtual-time-budget=6000 "$2" "file://$1#autoplay" 2>"$3"
}

check() { # name, page, charts expected at least
    local name=$1 page=$2 charts=$3 dom="$W/$1.dom" log="$W/$1.log"
    browse "$page" --dump-dom "$log" > "$dom"
    browse "$page" --screenshot="$SHOTS/$name.png" "$W/$name.shot.log" >/dev/null
    [ -s "$SHOTS/$name.png" ] || fail "$name: no screenshot"
    grep -q 'data-status="ready"' "$dom" || fail "$name: the page did not finish rendering"
    # No horizontal scrollbar at the widths a reader has: 900 and 1400 px.
    for width in 900 1400; do
        browse "$page" --dump-dom "$W/$name.$width.log" "$width" > "$W/$name.$width.dom"
        grep -q 'data-overflow-x="0"' "$W/$name.$width.dom" ||
            fail "$name: wider than a $width px window ($(grep -o 'data-overflow-x="[0-9]*"' "$W/$name.$width.dom"))"
    done
    grep -q 'data-errors="0"' "$dom" || fail "$name: errors on the page: $(grep -o 'This page hit an error[^<]*' "$dom")"
    if grep -E 'CONSOLE|Uncaught' "$log" "$W/$name.shot.log"; then
        fail "$name: console messages"
    fi
    # Every chart drew as many series as it has.
    python3 - "$dom" "$name" "$charts" <<'PY'
import re, sys
dom, name, least = open(sys.argv[1]).read(), sys.argv[2], int(sys.argv[3])
charts = re.findall(r'<div class="chart"([^>]*)>', dom)
if len(charts) < least:
    sys.exit(f"{name}: {len(charts)} charts, expected at least {least}")
for attrs in charts:
    title = re.search(r'data-chart="([^"]*)"', attrs).group(1)
    series = int(re.search(r'data-series="(\d+)"', attrs).group(1))
    drawn = re.search(r'data-drawn-series="(\d+)"', attrs)
    if drawn is None or int(drawn.group(1)) != series or series == 0:
        sys.exit(f"{name}: chart '{title}' drew {drawn and drawn.group(1)} of {series} series")
player = re.search(r'<section class="player"[^>]*>', dom)
if player:
    frame = int(re.search(r'data-frame="(\d+)"', player.group(0)).group(1))
    frames = int(re.search(r'data-frames="(\d+)"', player.group(0)).group(1))
    if not 0 < frame < frames:
        sys.exit(f"{name}: the player is at frame {frame} of {frames} after playing")
    # The robot chart shows 20 s around the frame (the whole trial where shorter).
    window = re.search(r'data-robot-window="([0-9.]+),([0-9.]+)"', player.group(0))
    if window:
        lo, hi = map(float, window.groups())
        at = frame * float(re.search(r'data-frame-seconds="([0-9.]+)"', player.group(0)).group(1))
        if not (lo - 1e-6 <= at <= hi + 1e-6 and hi - lo <= 20.0 + 1e-6 and (hi - lo >= 20.0 - 1e-6 or lo == 0)):
            sys.exit(f"{name}: the robot chart shows {lo}-{hi} s at {at} s")
        print(f"report test: {name}: robot chart window {lo}-{hi} s at {at} s", file=sys.stderr)
    print(f"report test: {name}: {len(charts)} charts drawn, player at frame {frame} of {frames}", file=sys.stderr)
else:
    print(f"report test: {name}: {len(charts)} charts drawn, no player", file=sys.stderr)
PY
}

check run "$W/run/report.html" 3
grep -q '"robots":4' "$W/run/report.html" || fail "run: the player is not the run's N = 4"
check n1024 "$W/n1024.html" 2
grep -q '"robots":1024' "$W/n1024.html" || fail "n1024: the player is not N = 1024"
# Two robots picked in turn, then the window resized: the chart of the
# first pick has left the page and must not be resized.
python3 - "$W/run/report.html" "$W/repick.html" <<'PY'
import sys
page = open(sys.argv[1]).read()
script = ('<script>addEventListener("load", () => setTimeout(() => {'
          ' const p = window.gpuAlignReport.player; p.pick(0); p.pick(1);'
          ' dispatchEvent(new Event("resize")); document.body.dataset.repicked = "1"; }, 200));</script>')
open(sys.argv[2], "w").write(page.replace("</body>", script + "</body>"))
PY
browse "$W/repick.html" --dump-dom "$W/repick.log" > "$W/repick.dom"
grep -q 'data-repicked="1"' "$W/repick.dom" || fail "repick: the picks did not run"
grep -q 'data-errors="0"' "$W/repick.dom" ||
    fail "repick: errors after a pick and a resize: $(grep -o 'This page hit an error[^<]*' "$W/repick.dom")"
check study "$W/study/report.html" 2
check scaling "$W/scaling/report.html" 4
say "ok (screenshots in $SHOTS)"
rm -rf "$W"
