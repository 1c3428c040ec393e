#!/usr/bin/env python3
"""The paper's unknowns against its Fig. 4 and Fig. 7: the small result
files of docs/reproduction/unknowns.toml's study, from its directory.

Usage: scripts/unknowns.py STUDY_DIR [STUDY_DIR…] OUT_DIR   (standard library only)

The first study holds the "paper" condition every other condition, of it
or of the studies after it (docs/reproduction/unknowns-combined.toml), is
tested against.

Writes to OUT_DIR:
  unknowns-runs.csv  per condition and seed: the training best's plateau
                     and the generation it reaches 95% of it, the same
                     for the post-evaluated best, and the negotiation
                     time at N = 3, 4, 6 of the run's best;
  unknowns.md        per condition: mean and sd across seeds of each,
                     against the paper's (≈ 0.7, ≈ 700, < 70 s), with
                     an exact two-sided Mann–Whitney U test against the
                     "paper" condition (the spec's reading);
  unknowns.svg       each condition's training best per seed, with the
                     paper's plateau (0.7) and its onset (≈ 700) marked.
A condition not yet done is listed as such.
"""
import csv
import itertools
import json
import statistics
import sys
import tomllib
from pathlib import Path

PAPER = {"plateau": 0.7, "onset": 700, "negotiation_s": 70}
SIZES = [3, 4, 6]


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def plateau_and_onset(gens, values):
    """Plateau: the mean over the last tenth of the rows. Onset: the first
    generation from which the running mean of the next tenth of the rows
    reaches 95% of the plateau (as scripts/summarise.py)."""
    window = max(1, len(values) // 10)
    plateau = sum(values[-window:]) / window
    for i in range(len(values) - window + 1):
        if sum(values[i:i + window]) / window >= 0.95 * plateau:
            return plateau, gens[i]
    return plateau, None


def mann_whitney(a, b):
    """U of a against b and the exact two-sided p (ties counted half)."""
    a, b = [x for x in a if x is not None], [x for x in b if x is not None]
    if not a or not b or (set(a) | set(b)) == {float("inf")}:
        return None, None

    def u_of(xs, ys):
        return sum((x > y) + 0.5 * (x == y) for x in xs for y in ys)

    u = u_of(a, b)
    pooled = a + b
    mean_u = len(a) * len(b) / 2
    extreme = 0
    total = 0
    for pick in itertools.combinations(range(len(pooled)), len(a)):
        chosen = set(pick)
        xs = [pooled[i] for i in pick]
        ys = [pooled[i] for i in range(len(pooled)) if i not in chosen]
        total += 1
        if abs(u_of(xs, ys) - mean_u) >= abs(u - mean_u) - 1e-12:
            extreme += 1
    return u, extreme / total


def runs_of(study, label):
    """(seed, run folder) of a condition's finished tasks."""
    out = []
    for task in sorted((study / label).glob("seeds-*")):
        if not (task / "task-done.json").exists():
            continue
        for run in sorted(task.glob("seed-*"), key=lambda p: int(p.name[5:])):
            out.append((int(run.name[5:]), run))
    return out


def mean_sd(values):
    xs = [x for x in values if x is not None]
    if not xs:
        return "–"
    fmt = (lambda x: f"{x:.0f}") if max(abs(x) for x in xs) >= 10 else (lambda x: f"{x:.3f}")
    missing = "" if len(xs) == len(values) else f" ({len(xs)} of {len(values)})"
    if len(xs) == 1:
        return fmt(xs[0]) + missing
    return f"{fmt(statistics.mean(xs))} ± {fmt(statistics.stdev(xs))}{missing}"


def main(studies, out):
    out.mkdir(parents=True, exist_ok=True)
    labels = []
    for study in studies:
        spec = tomllib.loads((study / "study.toml").read_text())
        labels += [(study, c["label"]) for c in spec["conditions"]]
    rows, curves, pending = [], {}, []
    for study, label in labels:
        runs = runs_of(study, label)
        if not runs:
            pending.append(label)
            continue
        curves[label] = []
        for seed, run in runs:
            training = read_csv(run / "fitness.csv")
            gens = [int(r["generation"]) for r in training]
            best = [float(r["best"]) for r in training]
            curves[label].append(best)
            t_plateau, t_onset = plateau_and_onset(gens, best)
            post = read_csv(run / "post.csv")
            p_plateau, p_onset = plateau_and_onset(
                [int(r["generation"]) for r in post], [float(r["mean"]) for r in post])
            negotiation, final = {}, {}
            summary = run / "polarisation" / "summary.csv"
            if summary.exists():
                for r in read_csv(summary):
                    negotiation[int(r["robots"])] = float(r["negotiation_s"]) if r["negotiation_s"] else None
                    final[int(r["robots"])] = float(r["final_polarisation"])
            evolved = json.loads((run / "best-evolved.json").read_text())
            rows.append({
                "condition": label,
                "seed": seed,
                "training_plateau": round(t_plateau, 6),
                "training_onset": t_onset,
                "post_plateau": round(p_plateau, 6),
                "post_onset": p_onset,
                "best_evolved_mean": round(evolved["post_mean"], 6),
                **{f"negotiation_s_n{n}": negotiation.get(n) for n in SIZES},
                "final_polarisation_n4": final.get(4),
            })
    with open(out / "unknowns-runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    def column(label, key):
        return [r[key] for r in rows if r["condition"] == label]

    keys = [("training_plateau", "training plateau"), ("training_onset", "training onset (gen)"),
            ("post_plateau", "post-evaluated plateau"), ("post_onset", "post onset (gen)")] + \
           [(f"negotiation_s_n{n}", f"negotiation N = {n} (s)") for n in SIZES] + \
           [("final_polarisation_n4", "final P, N = 4 (rad)")]
    lines = ["| condition | runs | " + " | ".join(name for _, name in keys) + " | seeds < 70 s at N = 3, 4, 6 |",
             "|---" * (len(keys) + 3) + "|",
             "| the paper | 10 | ≈ 0.7 | ≈ 700 | | | < 70 | < 70 | < 70 | \"extreme\" | its one best genotype |"]
    tests = ["| condition | " + " | ".join(name for _, name in keys) + " |", "|---" * (len(keys) + 1) + "|"]
    for label in curves:
        cells = [mean_sd(column(label, k)) for k, _ in keys]
        fast = sum(all(r[f"negotiation_s_n{n}"] is not None and r[f"negotiation_s_n{n}"] < 70 for n in SIZES)
                   for r in rows if r["condition"] == label)
        lines.append(f"| {label} | {len(column(label, 'seed'))} | " + " | ".join(cells) + f" | {fast} |")
        if label != "paper" and "paper" in curves:
            ps = []
            for k, _ in keys:
                # A seed that never negotiates ranks above every time.
                never = float("inf") if k.startswith("negotiation") else None
                a = [never if x is None else x for x in column(label, k)]
                b = [never if x is None else x for x in column("paper", k)]
                u, p = mann_whitney(a, b)
                ps.append("–" if p is None else f"U = {u:g}, p = {p:.3f}")
            tests.append(f"| {label} | " + " | ".join(ps) + " |")
    # Fig. 4 plots "the average fitness of the best groups at each
    # generation of the three best performing evolutionary runs": the mean
    # curve of each condition's 3 runs of highest plateau.
    fig4 = ["", "As the paper's Fig. 4 is drawn (the mean training best of each condition's "
            "3 runs of highest plateau): its plateau and the generation it reaches 95% of it.", "",
            "| condition | plateau | onset (gen) |", "|---|---|---|", "| the paper | ≈ 0.7 | ≈ 700 |"]
    for label, runs in curves.items():
        best3 = sorted(runs, key=lambda c: -sum(c[-len(c) // 10:]))[:3]
        length = min(len(c) for c in best3)
        mean = [sum(c[g] for c in best3) / len(best3) for g in range(length)]
        plateau, onset = plateau_and_onset(list(range(length)), mean)
        fig4.append(f"| {label} | {plateau:.3f} | {onset} |")
    text = ["Mean ± sd across seeds (negotiation: the seed's best-evolved genotype, "
            "30 trials; the mean and sd are over the seeds whose mean polarisation comes to stay "
            "below π/4, their count in brackets when not all 5; the test ranks a seed that never "
            "does above every time).", ""]
    text += lines + ["", "Exact two-sided Mann–Whitney U against the `paper` condition "
                      f"({len(column('paper', 'seed'))} seeds each):", ""]
    text += tests
    text += fig4
    if pending:
        text += ["", "Not done yet: " + ", ".join(pending) + "."]
    (out / "unknowns.md").write_text("\n".join(text) + "\n")
    (out / "unknowns.svg").write_text(figure(curves))
    print(f"wrote {out}/unknowns-runs.csv, unknowns.md, unknowns.svg ({len(rows)} runs)")


def figure(curves):
    """Small multiples: each condition's training best per seed (every
    5th generation), the paper's plateau 0.7 dashed and its onset ≈ 700
    dotted."""
    cols, w, h, pad = 4, 260, 170, 38
    rows = (len(curves) + cols - 1) // cols
    width, height = cols * w + 20, rows * h + 50
    palette = ["#0072b2", "#e69f00", "#009e73", "#d55e00", "#cc79a7"]
    s = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
         f'font-family="DejaVu Sans, sans-serif" font-size="11">',
         f'<rect width="{width}" height="{height}" fill="white"/>',
         f'<text x="12" y="20" font-size="14" font-weight="bold">Training best FF per seed, by condition '
         f'(dashed: the paper\'s plateau 0.7; dotted: its onset ≈ 700)</text>']
    for k, (label, runs) in enumerate(curves.items()):
        x0, y0 = 10 + (k % cols) * w, 40 + (k // cols) * h
        pw, ph = w - pad - 10, h - 48
        gx = lambda g: x0 + pad + g / 1000 * pw
        gy = lambda v: y0 + 18 + (1 - v) * ph
        s.append(f'<text x="{x0 + pad}" y="{y0 + 12}" font-weight="bold">{label}</text>')
        s.append(f'<rect x="{x0 + pad}" y="{y0 + 18}" width="{pw}" height="{ph}" fill="none" stroke="#999"/>')
        for v in (0, 0.5, 1):
            s.append(f'<text x="{x0 + pad - 4}" y="{gy(v) + 4}" text-anchor="end">{v:g}</text>')
        for g in (0, 500, 1000):
            s.append(f'<text x="{gx(g)}" y="{y0 + 18 + ph + 13}" text-anchor="middle">{g}</text>')
        s.append(f'<line x1="{gx(0)}" x2="{gx(1000)}" y1="{gy(0.7)}" y2="{gy(0.7)}" stroke="#444" stroke-dasharray="5,3"/>')
        s.append(f'<line x1="{gx(700)}" x2="{gx(700)}" y1="{gy(0)}" y2="{gy(1)}" stroke="#444" stroke-dasharray="1,3"/>')
        for i, best in enumerate(runs):
            pts = " ".join(f"{gx(g):.1f},{gy(best[g]):.1f}" for g in range(0, len(best), 5))
            s.append(f'<polyline points="{pts}" fill="none" stroke="{palette[i % 5]}" stroke-width="1"/>')
    s.append(f'<text x="{width / 2}" y="{height - 6}" text-anchor="middle">generation</text>')
    s.append("</svg>")
    return "\n".join(s) + "\n"


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main([Path(a) for a in sys.argv[1:-1]], Path(sys.argv[-1]))
