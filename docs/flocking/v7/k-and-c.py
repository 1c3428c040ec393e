"""FLOCKING.md's "Does K hide shedding?" table: for each directory of
post-evaluation rows (scaling.csv copies, post-*.csv), the mean over its
picks of F_e, of K and C over the second half (half_not_alone,
half_cluster), of Φ (travel) and of R over the second half (half_order),
per layout and N. Usage: k-and-c.py DIR [DIR ...]."""
import csv
import glob
import os
import statistics as st
import sys

print("| picks | layout | N | picks × 50 trials | F_e | K (2nd half) | C (2nd half) | Φ | R (2nd half) |")
print("|---|---|---|---|---|---|---|---|---|")
for root in sys.argv[1:]:
    rows = {}
    for f in sorted(glob.glob(f"{root}/post-*.csv")):
        for r in csv.DictReader(open(f)):
            rows.setdefault((r["layout"], int(r["robots"])), []).append(r)
    for (layout, n), picks in sorted(rows.items()):
        m = lambda k: st.mean(float(r[k]) for r in picks)
        cols = ["mean_f", "half_not_alone", "half_cluster", "travel", "half_order"]
        print(f"| {os.path.basename(root.rstrip('/'))} | {layout} | {n} | {len(picks)} | "
              + " | ".join(f"{m(k):.3f}" for k in cols) + " |")
