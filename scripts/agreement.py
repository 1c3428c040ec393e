#!/usr/bin/env python3
"""How closely two `gpu-align evaluate --json` outputs of the same trials
agree: trials identical to the bit, within 1e-4, and the mean difference.

Usage: scripts/agreement.py A.json B.json [LABEL]
"""
import json
import sys


def fitness(path):
    return [t["fitness"] for g in json.load(open(path)) for t in g["trials"]]


a, b = fitness(sys.argv[1]), fitness(sys.argv[2])
if len(a) != len(b):
    sys.exit(f"{sys.argv[1]} has {len(a)} trials, {sys.argv[2]} {len(b)}")
identical = sum(x == y for x, y in zip(a, b))
close = sum(abs(x - y) <= 1e-4 for x, y in zip(a, b))
mean = sum(abs(x - y) for x, y in zip(a, b)) / len(a)
label = sys.argv[3] if len(sys.argv) > 3 else f"{sys.argv[1]} vs {sys.argv[2]}"
print(f"{label}: {identical}/{len(a)} trials identical, {close}/{len(a)} within 1e-4, "
      f"mean |difference| {mean:.2e}")
