#!/usr/bin/env python3
"""Controllers that scale: the small result files of
docs/scaling/scalable.toml's study, from its directory.

Usage: scripts/scalable.py STUDY_DIR OUT_DIR [GPU_ALIGN]   (standard library only)

Every finished run's best evolved genotype (the study's pick: the highest
post-evaluated mean at the condition's target size) is scored the same
way for every approach: the order parameter R over the second half of
1500-step trials (`fitness.measure = "order"`), on its own layout at
N = 32 and 256, 30 trials with keys (2026, k). The best run of each
condition (highest at N = 256) then goes through `gpu-align scaling`
under R on ring, grid and disc from N = 4 to 65534 (30 trials up to
N = 1024, 4 at 4096 and 65534).

Writes to OUT_DIR:
  scalable-runs.csv       per condition and seed: R at N = 32 and 256, the
                          training's last stage, the evolution's wall time;
  scalable.md             per condition: mean ± sd across seeds, an exact
                          two-sided Mann–Whitney U test of R at N = 256
                          against the fixed-N order fitness of the same
                          layout, and the best run's R against N per layout;
  scalable/LABEL.json     each condition's best genotype;
  scalable/LABEL/         its `gpu-align scaling` (scaling.csv, plots);
  scalable/LABEL-training.svg  the condition's training curves (the
                          study's fitness-runs.svg);
  best-scalable.json      the genotype with the highest R at N = 256 on grid.
Results already in OUT_DIR are kept (delete a file to redo it).
"""

import csv
import json
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from unknowns import mann_whitney, mean_sd, read_csv, runs_of  # noqa: E402

SIZES = (32, 256)
KEYS = ("--trials", "30", "--seed", "2026")
SMALL = "4,16,64,256,1024"
LARGE = "4096,65534"


def layout_of(spec, label):
    cond = next(c for c in spec["conditions"] if c["label"] == label)
    return cond["overrides"]["arena.layout"]


def order_config(tmp):
    path = Path(tmp) / "order.toml"
    path.write_text('[fitness]\nmeasure = "order"\n')
    return path


def evaluate(binary, genotype, config, layout, n):
    out = subprocess.run(
        [binary, "evaluate", "--genotype", str(genotype), "--config", str(config),
         "--layout", layout, "--robots", str(n), *KEYS, "--json", "--backend", "cpu"],
        check=True, capture_output=True, text=True).stdout
    return json.loads(out)[0]["mean"]


def scaling(binary, genotype, config, out):
    """Both halves of the sizes into one scaling.csv (and the plots of the larger)."""
    if (out / "scaling.csv").exists():
        return
    parts = []
    for robots, trials in ((SMALL, "30"), (LARGE, "4")):
        part = out / f"part-{trials}"
        subprocess.run(
            [binary, "scaling", "--genotype", str(genotype), "--config", str(config),
             "--layouts", "ring,grid,disc", "--robots", robots, "--trials", trials,
             "--seed", "2026", "--backend", "cpu", "--out", str(part), "--force"],
            check=True, stdout=subprocess.DEVNULL)
        parts.append(part)
    rows = []
    for part in parts:
        rows += read_csv(part / "scaling.csv")
    rows.sort(key=lambda r: (["ring", "grid", "disc"].index(r["layout"]), int(r["robots"])))
    with open(out / "scaling.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for svg in parts[0].glob("*.svg"):
        shutil.copy(svg, out / svg.name)
    for part in parts:
        shutil.rmtree(part)


def main(study, out, binary):
    spec = tomllib.loads((study / "study.toml").read_text())
    labels = [c["label"] for c in spec["conditions"]]
    (out / "scalable").mkdir(parents=True, exist_ok=True)
    runs_csv = out / "scalable-runs.csv"
    done = {(r["condition"], r["seed"]): r for r in read_csv(runs_csv)} if runs_csv.exists() else {}
    rows, pending = [], []
    with tempfile.TemporaryDirectory() as tmp:
        config = order_config(tmp)
        for label in labels:
            runs = runs_of(study, label)
            if not runs:
                pending.append(label)
                continue
            layout = layout_of(spec, label)
            for seed, run in runs:
                row = done.get((label, str(seed)))
                if row is None:
                    training = read_csv(run / "fitness.csv")
                    best = json.loads((run / "best-evolved.json").read_text())
                    row = {
                        "condition": label,
                        "layout": layout,
                        "seed": seed,
                        "best_generation": best["generation"],
                        "post_mean": best["post_mean"],
                        "last_robots": training[-1].get("robots") or "",
                        # The batch's evaluation time, shared by its seeds.
                        "evolution_s": round(sum(float(r["seconds"]) for r in training), 1),
                    }
                    for n in SIZES:
                        row[f"order_{n}"] = evaluate(binary, run / "best-evolved.json", config, layout, n)
                rows.append(row)
        with open(runs_csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)

        by_label = {}
        for r in rows:
            by_label.setdefault(r["condition"], []).append(r)
        bests = {}
        for label, rs in by_label.items():
            best = max(rs, key=lambda r: float(r["order_256"]))
            run = dict(runs_of(study, label))[int(best["seed"])]
            genotype = out / "scalable" / f"{label}.json"
            shutil.copy(run / "best-evolved.json", genotype)
            shutil.copy(run.parent / "fitness-runs.svg", out / "scalable" / f"{label}-training.svg")
            scaling(binary, genotype, config, out / "scalable" / label)
            bests[label] = (best, genotype)
        grid = [(float(b["order_256"]), g) for b, g in bests.values() if b["layout"] == "grid"]
        if grid:
            shutil.copy(max(grid)[1], out / "best-scalable.json")

    md = ["| condition | seeds | R at N = 32 | R at N = 256 | p (N = 256, against order-32 of its layout) "
          "| last N of training | evolution (3 seeds together) |",
          "|---|---:|---|---|---:|---|---:|"]
    for label, rs in by_label.items():
        base = by_label.get(f"order-32-{rs[0]['layout']}")
        p = "–"
        if base and base is not rs:
            _, p_value = mann_whitney([float(r["order_256"]) for r in rs],
                                      [float(r["order_256"]) for r in base])
            p = f"{p_value:.2f}"
        last = sorted({r["last_robots"] for r in rs if r["last_robots"]}, key=int)
        md.append(f"| {label} | {len(rs)} | {mean_sd([float(r['order_32']) for r in rs])} "
                  f"| {mean_sd([float(r['order_256']) for r in rs])} | {p} "
                  f"| {', '.join(last) or '–'} | {float(rs[0]['evolution_s']):.0f} s |")
    md += ["", "Each condition's best run under `gpu-align scaling` (R over the second half, "
           "mean over 30 trials to N = 1024, 4 at 4096 and 65534):", ""]
    sizes = [4, 16, 64, 256, 1024, 4096, 65534]
    md.append("| condition | layout | " + " | ".join(f"N = {n}" for n in sizes) + " |")
    md.append("|---|---|" + "---:|" * len(sizes))
    for label, (best, _) in bests.items():
        table = read_csv(out / "scalable" / label / "scaling.csv")
        for layout in ("ring", "grid", "disc"):
            cells = {int(r["robots"]): float(r["mean_f"]) for r in table if r["layout"] == layout}
            md.append(f"| {label} (seed {best['seed']}) | {layout} | "
                      + " | ".join(f"{cells[n]:.3f}" if n in cells else "–" for n in sizes) + " |")
    if pending:
        md += ["", "Not finished yet: " + ", ".join(pending) + "."]
    (out / "scalable.md").write_text("\n".join(md) + "\n")
    print(f"wrote {out}/scalable-runs.csv, scalable.md ({len(rows)} runs; pending: {pending or 'none'})")


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    main(Path(sys.argv[1]), Path(sys.argv[2]),
         sys.argv[3] if len(sys.argv) == 4 else "target/release/gpu-align")
