"""FLOCKING.md's "Does K hide shedding?" table: for each directory of
post-evaluation rows (scaling.csv copies, post-*.csv), the mean over its
picks of F_e, of K and C over the second half (half_not_alone,
half_cluster), of Φ (travel) and of R over the second half (half_order),
per layout and N. Usage: k-and-c.py [--by-condition] DIR [DIR ...];
with --by-condition a row per condition (post-CONDITION-seedS.csv) of
each directory, with the standard error of C over its picks."""
import csv
import glob
import os
import re
import statistics as st
import sys

args = sys.argv[1:]
by_condition = "--by-condition" in args
roots = [a for a in args if a != "--by-condition"]
se = lambda v: st.stdev(v) / len(v) ** 0.5 if len(v) > 1 else 0.0
print("| picks | layout | N | picks × 50 trials | F_e | K (2nd half) | C (2nd half) | Φ | R (2nd half) |")
print("|---|---|---|---|---|---|---|---|---|")
for root in roots:
    rows = {}
    for f in sorted(glob.glob(f"{root}/post-*.csv")):
        name = re.sub(r"^post-|-seed\d+\.csv$", "", os.path.basename(f))
        group = name if by_condition else os.path.basename(root.rstrip('/'))
        for r in csv.DictReader(open(f)):
            rows.setdefault((group, r["layout"], int(r["robots"])), []).append(r)
    for (group, layout, n), picks in sorted(rows.items(), key=lambda kv: (kv[0][1], kv[0][2], kv[0][0])):
        m = lambda k: st.mean(float(r[k]) for r in picks)
        cols = ["mean_f", "half_not_alone", "half_cluster", "travel", "half_order"]
        cells = [f"{m(k):.3f}" for k in cols]
        if by_condition:
            cells[2] += f" ± {se([float(r['half_cluster']) for r in picks]):.3f}"
        print(f"| {group} | {layout} | {n} | {len(picks)} | " + " | ".join(cells) + " |")
