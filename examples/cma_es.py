#!/usr/bin/env python3
"""Evolve an alignment controller with CMA-ES on gpu-align's fitness.

The paper's trial budget: each generation scores 80 genotypes on 8 fresh
trials (the GA's trial keys: seed, 8·g + e), so a generation costs the
same robot-steps as one of `gpu-align evolve`. Prints the best and mean
FF of each generation; --csv writes them, --best writes the final
distribution mean as a genotype file that `gpu-align evaluate` reads.

    pip install ./python cma
    python3 examples/cma_es.py --generations 1000 --seed 1 --csv cma-1.csv
"""

import argparse
import json
import sys
import time

import cma
import numpy as np

import gpu_align


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--generations", type=int, default=1000)
    p.add_argument("--seed", type=int, default=1, help="CMA-ES's seed and the trials' seed")
    p.add_argument("--population", type=int, default=80, help="genotypes per generation (the GA's 80)")
    p.add_argument("--trials", type=int, default=8, help="trials per genotype (the GA's 8)")
    p.add_argument("--sigma0", type=float, default=0.25, help="initial step size, genes in [0, 1]")
    p.add_argument("--robots", type=int, default=None)
    p.add_argument("--steps", type=int, default=None)
    p.add_argument("--backend", default="auto", choices=["auto", "cpu", "gpu"])
    p.add_argument("--csv", help="write generation,best,mean,robot_steps,seconds here")
    p.add_argument("--best", help="write the final distribution mean here as {\"genes\": [...]}")
    args = p.parse_args()

    overrides = {k: v for k, v in (("robots", args.robots), ("steps", args.steps)) if v is not None}
    model = gpu_align.Model(**overrides)
    print(f"# {model.describe(args.backend)}; N = {model.robots}, T = {model.steps}", flush=True)
    es = cma.CMAEvolutionStrategy(
        np.full(gpu_align.GENES, 0.5),
        args.sigma0,
        {"bounds": [0.0, 1.0], "popsize": args.population, "seed": args.seed, "verbose": -9},
    )
    out = open(args.csv, "w") if args.csv else None
    if out:
        out.write("generation,best,mean,robot_steps,seconds\n")
    robot_steps = 0
    start = time.monotonic()
    for g in range(args.generations):
        genes = np.clip(np.asarray(es.ask()), 0.0, 1.0)
        fitness = model.evaluate(
            genes, seed=args.seed, first_trial=g * args.trials, trials=args.trials, backend=args.backend
        )
        ff = fitness.astype(np.float64).mean(axis=1)
        es.tell(list(genes), list(-ff))
        robot_steps += fitness.size * model.robots * model.steps
        line = f"{g},{ff.max():.6f},{ff.mean():.6f},{robot_steps},{time.monotonic() - start:.3f}"
        if out:
            out.write(line + "\n")
            out.flush()
        print(f"generation {g}: best FF {ff.max():.4f}, mean {ff.mean():.4f}", flush=True)
    if out:
        out.close()
    if args.best:
        mean = np.clip(es.result.xfavorite, 0.0, 1.0).astype(np.float32)
        with open(args.best, "w") as f:
            json.dump({"genes": [float(x) for x in mean]}, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
