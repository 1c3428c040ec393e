#!/usr/bin/env python3
"""What a v7 flock's network does with range and proximity (docs/FLOCKING.md,
"What the v7 controllers do with range and proximity"; issue 48 part 4).

Traces trials 0..K-1 of keys (seed, k) with the Python module (the
columns of `gpu-align trace`; `pip install ./python`) and reads the
robot-steps in which exactly one of the eight IR sensors received a
signal (range sensing: I_S, the largest q = 1 - d'/(2 range_m) of the
signals on it; binary sensing: S, one bin), and, with proximity sensors, those in which exactly one
proximity sensor sees a body (x_j > 0). For each, binned by the level
the network reads (q, or x_j):

- toward: the mean of c * sign(sin beta), c the right-wheel command (a
  positive c turns counter-clockwise, toward positive bearings), beta
  the sensor's bearing; > 0 turns toward the signal or body, < 0 away;
- a, b: the least-squares fit c = a sin beta + b sin psi + k (psi the
  heading sector's centre, 45 degrees a sector, heading messages only):
  a the pull toward the side heard, b the turn toward the sender's
  heading.

  docs/flocking/v7/senses-use.py --genotype G --config C [--robots N]
      [--layout L] [--trials K] [--seed S] [--label X]
      [--csv OUT.csv]

Prints one table; --csv appends its rows (label, input, bin, n, toward,
a, b) for docs/flocking/v7/senses-use.csv.
"""
import argparse
import csv
import json
import math
import os

import numpy as np

import gpu_align

SENSORS_DEG = np.array([-17.0, -50.0, -90.0, -150.0, 150.0, 90.0, 50.0, 17.0])
RANGE_BINS = [0.0, 0.6, 0.7, 0.8, 0.9, 1.0001]
PROXIMITY_BINS = [0.0, 0.25, 0.5, 0.75, 1.0001]


def trace(args, trial):
    """One trial's trace, a dict of NumPy columns (the Python module's)."""
    overrides = {k: v for k, v in (("robots", args.robots), ("layout", args.layout)) if v}
    model = gpu_align.Model(args.config, **overrides)
    with open(args.genotype) as f:
        genes = json.load(f)["genes"]
    columns = model.trace(genes, seed=args.seed, trial=trial, backend="cpu", frame=False)
    return {k: np.asarray(v, dtype=np.float64) for k, v in columns.items()}


def one_lit(levels):
    """Rows where exactly one of the eight levels is > 0: (mask, sensor, level)."""
    lit = levels > 0
    single = lit.sum(axis=1) == 1
    sensor = np.argmax(lit, axis=1)
    level = levels[np.arange(len(levels)), sensor]
    return single, sensor, level


def fit(c, sin_beta, sin_psi):
    """a, b of c = a sin beta + b sin psi + k (b NaN without headings)."""
    if np.all(np.isnan(sin_psi)):
        x = np.column_stack([sin_beta, np.ones_like(c)])
        coef, *_ = np.linalg.lstsq(x, c, rcond=None)
        return coef[0], math.nan
    x = np.column_stack([sin_beta, sin_psi, np.ones_like(c)])
    coef, *_ = np.linalg.lstsq(x, c, rcond=None)
    return coef[0], coef[1]


def rows_for(name, levels, c, sector, bins):
    single, sensor, level = one_lit(levels)
    beta = np.radians(SENSORS_DEG[sensor])
    psi = np.radians(sector * 45.0)
    out = []
    edges = list(zip(bins[:-1], bins[1:])) + [(bins[0], bins[-1])]
    for lo, hi in edges:
        m = single & (level > lo) & (level < hi) & ~np.isnan(c)
        n = int(m.sum())
        label = "all" if (lo, hi) == (bins[0], bins[-1]) else f"({lo:.2f}, {min(hi, 1):.2f}]"
        if n < 30:
            out.append((name, label, n, math.nan, math.nan, math.nan))
            continue
        toward = float(np.mean(c[m] * np.sign(np.sin(beta[m]))))
        a, b = fit(c[m], np.sin(beta[m]), np.sin(psi[m]))
        out.append((name, label, n, toward, a, b))
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--genotype", required=True)
    p.add_argument("--config", required=True)
    p.add_argument("--robots", type=int)
    p.add_argument("--layout")
    p.add_argument("--trials", type=int, default=2)
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--label", default="")
    p.add_argument("--csv")
    args = p.parse_args()

    parts = [trace(args, k) for k in range(args.trials)]
    cols = {k: np.concatenate([t[k] for t in parts]) for k in parts[0]}
    c = cols["command"]
    sector = cols.get("sector", np.full_like(c, np.nan))  # heading messages only
    if "i_s1" in cols:
        rows = rows_for("range q", np.column_stack([cols[f"i_s{j}"] for j in range(1, 9)]), c, sector, RANGE_BINS)
    else:
        rows = rows_for("binary", np.column_stack([cols[f"s{j}"] for j in range(1, 9)]), c, sector, [0.0, 1.0001])[:1]
    if "p1" in cols:
        prox = np.column_stack([cols[f"p{j}"] for j in range(1, 9)])
        rows += rows_for("proximity x", prox, c, sector, PROXIMITY_BINS)
    print(f"{args.label}: {args.trials} trials, {len(c)} robot-steps, command c sd {np.nanstd(c):.3f}")
    print(f"{'input':<12} {'level':<14} {'n':>8} {'toward':>8} {'a':>8} {'b':>8}")
    for name, level, n, toward, a, b in rows:
        print(f"{name:<12} {level:<14} {n:>8} {toward:>8.3f} {a:>8.3f} {b:>8.3f}")
    if args.csv:
        new = not os.path.exists(args.csv)
        with open(args.csv, "a", newline="") as f:
            w = csv.writer(f)
            if new:
                w.writerow(["label", "input", "level", "robot_steps", "toward", "a", "b"])
            for name, level, n, toward, a, b in rows:
                w.writerow([args.label, name, level, n, f"{toward:.4f}", f"{a:.4f}", f"{b:.4f}"])


if __name__ == "__main__":
    main()
