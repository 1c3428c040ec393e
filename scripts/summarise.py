#!/usr/bin/env python3
"""The small result files of the reproduction study, from its work directory.

Usage: scripts/summarise.py WORK_DIR OUT_DIR   (standard library only)

Writes to OUT_DIR: runs.csv (per condition and seed: training and
post-evaluated fitness, plateau and when it is reached), curves.csv (the
paper condition every 10th generation), ablation.csv, and copies of the
plots, polarisation tables, comparison tables and trace summaries.
"""
import csv
import json
import shutil
import sys
from pathlib import Path

CONDITIONS = ["paper", "ideal", "half-duplex", "pairs-mean"]
SEEDS = range(1, 11)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def plateau_and_onset(post):
    """Plateau: the mean post-evaluated best over the last tenth of the run.
    Onset: the first generation from which the running mean of the next
    tenth of the rows reaches 95% of the plateau."""
    means = [float(r["mean"]) for r in post]
    gens = [int(r["generation"]) for r in post]
    window = max(1, len(means) // 10)
    plateau = sum(means[-window:]) / window
    for i in range(len(means) - window + 1):
        if sum(means[i:i + window]) / window >= 0.95 * plateau:
            return plateau, gens[i]
    return plateau, None


def main(work, out):
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for condition in CONDITIONS:
        for seed in SEEDS:
            run = work / condition / f"seed-{seed}"
            if not (run / "post.csv").exists():
                continue
            training = read_csv(run / "fitness.csv")
            post = read_csv(run / "post.csv")
            best = json.loads((run / "best-evolved.json").read_text())
            plateau, onset = plateau_and_onset(post)
            at = lambda g: float(training[g]["best"]) if len(training) > g else ""
            rows.append({
                "condition": condition,
                "seed": seed,
                "training_best_g100": at(99),
                "training_best_g300": at(299),
                "training_best_final": at(len(training) - 1),
                "training_best_max": max(float(r["best"]) for r in training),
                "post_plateau": round(plateau, 6),
                "post_onset_generation": onset,
                "best_evolved_generation": best["generation"],
                "best_evolved_mean": best["post_mean"],
                "best_evolved_sem": best["post_sem"],
            })
    with open(out / "runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    with open(out / "curves.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["generation", "seed", "training_best", "training_mean", "post_mean", "post_sem"])
        for seed in SEEDS:
            run = work / "paper" / f"seed-{seed}"
            training = read_csv(run / "fitness.csv")
            post = {int(r["generation"]): r for r in read_csv(run / "post.csv")}
            for g in range(0, len(training), 10):
                p = post.get(g, {})
                w.writerow([g, seed, training[g]["best"], training[g]["mean"],
                            p.get("mean", ""), p.get("sem", "")])

    analysis = work / "analysis"
    with open(out / "ablation.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["robots", "genotype", "trials", "mean_f"])
        for n in (2, 4, 6):
            for which in ("best-evolved", "ablated"):
                path = analysis / f"ablation-n{n}-{which}.json"
                if path.exists():
                    v = json.loads(path.read_text())[0]
                    w.writerow([n, which, len(v["trials"]), v["mean"]])
            for m in (0, 6):
                path = analysis / f"content-n{n}-m{m}.json"
                if path.exists():
                    v = json.loads(path.read_text())[0]
                    w.writerow([n, f"received-message-{m:03b}", len(v["trials"]), v["mean"]])

    with open(out / "medium.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["robots", "medium", "trials", "mean_f"])
        for n in (4, 6):
            for m in ("slotted", "half-duplex", "ideal"):
                path = analysis / f"medium-n{n}-{m}.json"
                if path.exists():
                    v = json.loads(path.read_text())[0]
                    w.writerow([n, m, len(v["trials"]), v["mean"]])

    copies = [
        (work / "paper" / "fitness-runs.svg", "fitness-runs.svg"),
        (work / "paper" / "post-runs.svg", "post-runs.svg"),
        (work / "paper" / "best-evolved.json", "best-evolved.json"),
        (analysis / "polarisation.txt", "polarisation.txt"),
        (analysis / "trace-n2.txt", "trace-n2.txt"),
        (analysis / "trace-n4.txt", "trace-n4.txt"),
        (analysis / "fig8-n2.svg", "fig8-n2.svg"),
        (analysis / "replay-n4.svg", "replay-n4.svg"),
    ]
    best_seed = json.loads((work / "paper" / "best-evolved.json").read_text())["seed"]
    copies.append((work / "paper" / f"seed-{best_seed}" / "post.svg", "post-best-seed.svg"))
    for name in ["compare-own", "compare-slotted-max", "compare-slotted-max-n6"]:
        for ext in ("md", "csv"):
            copies.append((analysis / f"{name}.{ext}", f"{name}.{ext}"))
    for f in (analysis / "polarisation").glob("*"):
        copies.append((f, f"polarisation/{f.name}"))
    for src, dst in copies:
        if src.exists():
            (out / dst).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, out / dst)


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
