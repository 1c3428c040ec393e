#!/usr/bin/env python3
"""What a flock's network does with what it hears (docs/FLOCKING.md, part 4).

Runs `gpu-align trace` on trials 0..K-1 of a genotype under drive and
reads each robot-step where the robot heard exactly one sender on exactly
one sensor, and had heard that same sender on one sensor the step before.
Then asks:

- bearing: does the robot turn toward the side it hears a neighbour on?
  corr(c(t), sin beta(t)), beta the sensed bearing (the sensor's angle);
- drift: does the sensed bearing's change carry the relative heading, and
  does the turn follow it? dbeta = beta(t) - beta(t-1) against the true
  relative heading psi = theta_s - theta_r (corr with sin psi), against
  the true bearing's change, and corr(c(t), dbeta);
- the robot's own turn makes most of a bearing's change (a turn of d
  moves every bearing by -d), and its commands follow each other, so
  the drift's share is read with the robot's previous command c(t-1) in
  the fit: c = a sin beta + p c(t-1) + b dbeta + k, with and without the
  drift term, and how much of c's variance each explains; and the part of
  the true bearing's change that the robot's own turn did not make (what
  motion carries of psi at best) against sin psi, and whether the sensed
  change less the own turn follows it.

  scripts/flock-traces.py --genotype G --config C [--robots N --layout L]
      [--trials K] [--gpu-align PATH] [--csv OUT.csv]

Prints one table; --csv writes its numbers as one row per run of this
script (appended), for docs/flocking/traces.csv.
"""
import argparse
import csv
import io
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

SENSORS_DEG = [-17.0, -50.0, -90.0, -150.0, 150.0, 90.0, 50.0, 17.0]


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def trace(binary, args, trial):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "trace.csv")
        command = [binary, "trace", "--genotype", args.genotype, "--config", args.config,
                   "--seed", str(args.seed), "--trial", str(trial), "--output", out,
                   "--threads", "1"]
        if args.robots:
            command += ["--robots", str(args.robots)]
        if args.layout:
            command += ["--layout", args.layout]
        run = subprocess.run(command, capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit(f"flock-traces: {' '.join(command)} failed:\n{run.stderr}")
        with open(out) as f:
            rows = list(csv.DictReader(f))
    if "x" not in rows[0]:
        sys.exit("flock-traces: the config does not drive (no x, y columns)")
    return rows


def samples(rows):
    """(c, sin beta, dbeta, sin psi, true dbearing, c(t-1), own turn) per
    usable robot-step."""
    robots = 1 + max(int(r["robot"]) for r in rows)
    steps = len(rows) // robots
    get = lambda k, t: np.array([float(rows[t * robots + i][k]) for i in range(robots)])
    heading = np.stack([get("heading", t) for t in range(steps)])  # theta(t + 1)
    x = np.stack([get("x", t) for t in range(steps)])  # p(t + 1)
    y = np.stack([get("y", t) for t in range(steps)])
    command = np.stack([get("command", t) for t in range(steps)])
    senders = np.stack([get("senders", t) for t in range(steps)]).astype(np.int64)
    sensor_bits = np.stack([
        np.stack([get(f"s{k + 1}", t) for k in range(8)], axis=1) for t in range(steps)
    ]).astype(np.int64)
    out = []
    for t in range(2, steps):
        for r in range(robots):
            now, before = senders[t, r], senders[t - 1, r]
            if now == 0 or now & (now - 1) or now != before:
                continue
            if sensor_bits[t, r].sum() != 1 or sensor_bits[t - 1, r].sum() != 1:
                continue
            s = int(now).bit_length() - 1
            beta = math.radians(SENSORS_DEG[int(np.argmax(sensor_bits[t, r]))])
            beta_before = math.radians(SENSORS_DEG[int(np.argmax(sensor_bits[t - 1, r]))])
            # Step t's channel reads theta(t) and p(t): the rows of step t - 1.
            psi = wrap(heading[t - 1, s] - heading[t - 1, r])
            true_now = wrap(math.atan2(y[t - 1, s] - y[t - 1, r], x[t - 1, s] - x[t - 1, r]) - heading[t - 1, r])
            true_before = wrap(math.atan2(y[t - 2, s] - y[t - 2, r], x[t - 2, s] - x[t - 2, r]) - heading[t - 2, r])
            own_turn = wrap(heading[t - 1, r] - heading[t - 2, r])
            out.append((command[t, r], math.sin(beta), wrap(beta - beta_before),
                        math.sin(psi), wrap(true_now - true_before), command[t - 1, r], own_turn))
    return np.array(out).reshape(-1, 7)


def corr(a, b):
    if a.std() == 0 or b.std() == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def explained(columns, c):
    design = np.column_stack(columns + [np.ones_like(c)])
    coef, *_ = np.linalg.lstsq(design, c, rcond=None)
    residual = c - design @ coef
    return coef, 1 - residual.var() / c.var()


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--genotype", required=True)
    p.add_argument("--config", required=True)
    p.add_argument("--robots", type=int)
    p.add_argument("--layout")
    p.add_argument("--trials", type=int, default=8)
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--gpu-align", default="gpu-align")
    p.add_argument("--label", default="")
    p.add_argument("--csv")
    args = p.parse_args()
    data = np.concatenate([samples(trace(args.gpu_align, args, k)) for k in range(args.trials)])
    if len(data) < 10:
        sys.exit(f"flock-traces: only {len(data)} usable robot-steps")
    c, sin_beta, dbeta, sin_psi, true_dbeta, c_before, own_turn = data.T
    moved = dbeta != 0
    (a, p_, k), r2_bearing = explained([sin_beta, c_before], c)
    (a2, p2, b2, k2), r2_both = explained([sin_beta, c_before, dbeta], c)
    result = {
        "label": args.label,
        "robot_steps": len(c),
        "sensor_changed": float(moved.mean()),
        "corr_c_sin_beta": corr(c, sin_beta),
        "corr_dbeta_sin_psi": corr(dbeta, sin_psi),
        "corr_dbeta_true_dbearing": corr(dbeta, true_dbeta),
        "corr_true_dbearing_sin_psi": corr(true_dbeta, sin_psi),
        "corr_motion_dbearing_sin_psi": corr(true_dbeta + own_turn, sin_psi),
        "corr_sensed_motion_dbearing": corr(dbeta + own_turn, true_dbeta + own_turn),
        "corr_c_c_before": corr(c, c_before),
        "corr_c_dbeta": corr(c, dbeta),
        "corr_c_sin_psi": corr(c, sin_psi),
        "fit_bearing_a": float(a),
        "r2_bearing_previous": float(r2_bearing),
        "fit_drift_b": float(b2),
        "r2_bearing_previous_drift": float(r2_both),
    }
    width = max(len(k) for k in result)
    for key, value in result.items():
        print(f"{key:<{width}}  {value:.4f}" if isinstance(value, float) else f"{key:<{width}}  {value}")
    if args.csv:
        new = not os.path.exists(args.csv)
        with open(args.csv, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(result))
            if new:
                w.writeheader()
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in result.items()})


if __name__ == "__main__":
    main()
