"""FLOCKING.md's table of the N = 16 senses study's picks post-evaluated
(post-n16.sh): the mean F_e over the three seeds' picks ± its standard
error, and each pick's, per layout and N. Usage: post-table.py DIR, DIR
holding CONDITION-seedS/scaling.csv (or post-CONDITION-seedS.csv)."""
import csv
import os
import statistics as st
import sys

root = sys.argv[1]
cells = [("grid", "64"), ("grid", "256"), ("disc", "64"), ("disc", "256")]
print("| condition | " + " | ".join(f"{l} {n}" for l, n in cells) + " |")
print("|---" * (len(cells) + 1) + "|")
for c in ["v6", "range", "proximity", "both", "both-speed"]:
    scores = {}
    for s in (1, 2, 3):
        for f in (f"{root}/{c}-seed{s}/scaling.csv", f"{root}/post-{c}-seed{s}.csv"):
            if os.path.exists(f):
                for r in csv.DictReader(open(f)):
                    scores.setdefault((r["layout"], r["robots"]), []).append(float(r["mean_f"]))
    row = []
    for k in cells:
        v = scores.get(k, [])
        se = st.stdev(v) / len(v) ** 0.5 if len(v) > 1 else 0.0
        row.append(f"{st.mean(v):.3f} ± {se:.3f} ({', '.join(f'{x:.2f}' for x in v)})" if v else "")
    print(f"| {c} | " + " | ".join(row) + " |")
