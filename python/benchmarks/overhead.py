#!/usr/bin/env python3
"""What calling the evaluator from Python costs: `Model.evaluate` against
`gpu-align bench` (the Rust evaluator timed in Rust) on the same work,
8192 groups (1024 random genotypes × 8 trials), N = 4, in alternating
rounds in one run. Prints both medians and the overhead in percent.

    python3 python/benchmarks/overhead.py [--backend cpu] [--steps 1500] [--rounds 3]
"""

import argparse
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

import gpu_align

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(os.environ.get("GPU_ALIGN_BIN", ROOT / "target" / "release" / "gpu-align"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--backend", default="cpu", choices=["cpu", "gpu"])
    p.add_argument("--steps", type=int, default=1500)
    p.add_argument("--groups", type=int, default=8192)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()

    trials = 8
    model = gpu_align.Model(steps=args.steps)
    genes = np.random.default_rng(1).random((args.groups // trials, gpu_align.GENES))
    robot_steps = args.groups * model.robots * model.steps
    model.evaluate(genes, trials=trials, backend=args.backend)  # warm-up: pipelines, buffers
    python, rust = [], []
    for _ in range(args.rounds):
        times = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            model.evaluate(genes, trials=trials, backend=args.backend)
            times.append(time.perf_counter() - start)
        python.append(statistics.median(times))
        out = subprocess.run(
            [str(CLI), "bench", "--groups", str(args.groups), "--backends", args.backend,
             "--steps", str(args.steps), "--repeats", str(args.repeats), "--json"]
            + (["--gpu-layouts", "groups" if "Cpu" in model.describe("gpu") else "robots"] if args.backend == "gpu" else []),
            check=True, capture_output=True, text=True,
        ).stdout
        rust.append(json.loads(out)[0]["median_seconds"])
    print(f"# {model.describe(args.backend)}; {args.groups} groups, N = {model.robots}, T = {model.steps}")
    for r, (py, rs) in enumerate(zip(python, rust), 1):
        print(f"round {r}: Python {py:.4f} s ({robot_steps / py / 1e6:.2f} M robot-steps/s), "
              f"Rust {rs:.4f} s ({robot_steps / rs / 1e6:.2f} M/s), overhead {100 * (py / rs - 1):+.2f} %")
    py, rs = statistics.median(python), statistics.median(rust)
    print(f"median of rounds: overhead {100 * (py / rs - 1):+.2f} %")


if __name__ == "__main__":
    main()
