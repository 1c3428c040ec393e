"""FLOCKING.md's tables of the senses studies' picks post-evaluated
(post-n16.sh, post-n64.sh, post-network-n16.sh): the mean F_e over the seeds' picks ± its
standard error, and each pick's, per layout and N. Usage: post-table.py
DIR [LAYOUT:N ...], DIR holding CONDITION-seedS/scaling.csv (or
post-CONDITION-seedS.csv); the cells default to grid and disc at 64 and
256."""
import csv
import glob
import os
import re
import statistics as st
import sys

root = sys.argv[1]
cells = [tuple(c.split(":")) for c in sys.argv[2:]] or [
    ("grid", "64"), ("grid", "256"), ("disc", "64"), ("disc", "256")]
print("| condition | " + " | ".join(f"{l} {n}" for l, n in cells) + " |")
print("|---" * (len(cells) + 1) + "|")
# Each file's condition is its name (or its directory's) less "post-" and
# "-seedS"; the conditions in the studies' order, then any other.
files = {}
for f in sorted(glob.glob(f"{root}/*-seed*/scaling.csv") + glob.glob(f"{root}/post-*-seed*.csv")):
    name = os.path.basename(os.path.dirname(f)) if f.endswith("/scaling.csv") else os.path.basename(f)
    files.setdefault(re.sub(r"^post-|-seed\d+(\.csv)?$", "", name), []).append(f)
order = ["start", "flock", "flock-cluster", "v6", "range", "proximity", "both", "both-speed", "v6-from-pick", "both-from-pick"]
for c in [c for c in order if c in files] + sorted(set(files) - set(order)):
    scores = {}
    for f in files[c]:
        for r in csv.DictReader(open(f)):
            scores.setdefault((r["layout"], r["robots"]), []).append(float(r["mean_f"]))
    row = []
    for k in cells:
        v = scores.get(k, [])
        se = st.stdev(v) / len(v) ** 0.5 if len(v) > 1 else 0.0
        row.append(f"{st.mean(v):.3f} ± {se:.3f} ({', '.join(f'{x:.2f}' for x in v)})" if v else "")
    print(f"| {c} | " + " | ".join(row) + " |")
