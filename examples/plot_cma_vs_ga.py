#!/usr/bin/env python3
"""Best FF per generation of CMA-ES runs (examples/cma_es.py --csv) against
GA runs (`gpu-align evolve` run directories), at equal robot-steps per
generation: one thin line per run, the mean over runs thick. Needs
matplotlib.

    python3 examples/plot_cma_vs_ga.py --ga runs/ga/seed-{1,2,3} --cma cma-{1,2,3}.csv --out cma-vs-ga.svg
"""

import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def best_column(path):
    with open(path) as f:
        return np.array([float(row["best"]) for row in csv.DictReader(f)])


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--ga", nargs="+", required=True, help="GA run directories (each with fitness.csv)")
    p.add_argument("--cma", nargs="+", required=True, help="CMA-ES CSV files")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for label, paths, colour in [
        ("GA (the paper's, gpu-align evolve)", [f"{d}/fitness.csv" for d in args.ga], "tab:blue"),
        ("CMA-ES (examples/cma_es.py)", args.cma, "tab:red"),
    ]:
        runs = [best_column(path) for path in paths]
        n = min(len(r) for r in runs)
        for r in runs:
            ax.plot(r[:n], color=colour, alpha=0.3, linewidth=0.8)
        ax.plot(np.mean([r[:n] for r in runs], axis=0), color=colour, linewidth=2,
                label=f"{label}, mean of {len(runs)} runs")
    ax.set_xlabel("generation (80 genotypes × 8 trials × 4 robots × 1500 steps each)")
    ax.set_ylabel("best FF of the generation")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(args.out)


if __name__ == "__main__":
    main()
