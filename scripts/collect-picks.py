#!/usr/bin/env python3
"""The picks of a study through `gpu-align scaling`, one row per run.

scripts/channel-or-search.sh writes each run's pick scaled to
PICKS/<condition>/<seeds-…>/scaling.csv (and …-65534/ where it ran);
this joins them with the run's post-evaluation into one CSV:

    scripts/collect-picks.py STUDY_DIR PICKS_DIR > picks.csv
"""
import csv
import json
import sys
from pathlib import Path


def scores(path):
    if not path.is_file():
        return {}
    with path.open() as f:
        return {int(r["robots"]): (r["mean_f"], r["sem_f"]) for r in csv.DictReader(f)}


def main(study, picks):
    sizes = [32, 256, 1024, 4096, 65534]
    out = csv.writer(sys.stdout, lineterminator="\n")
    out.writerow(["condition", "seed", "generation", "post_mean", "post_sem"]
                 + [f"{k}_{n}" for n in sizes for k in ("R", "sem")])
    for run in sorted(Path(study).glob("*/seeds-*")):
        best = run / "best-evolved.json"
        if not best.is_file():
            continue
        b = json.loads(best.read_text())
        pick = Path(picks) / run.parent.name / run.name
        r = scores(pick / "scaling.csv") | scores(Path(f"{pick}-65534") / "scaling.csv")
        out.writerow([run.parent.name, b["seed"], b["generation"], b["post_mean"], b["post_sem"]]
                     + [v for n in sizes for v in r.get(n, ("", ""))])


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip())
    main(*sys.argv[1:])
