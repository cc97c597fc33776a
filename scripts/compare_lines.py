#!/usr/bin/env python3
"""Paired comparison of two `eval_generalization --json` results on the same lines.

Usage: scripts/compare_lines.py BEFORE.json AFTER.json [BEFORE2.json AFTER2.json ...] [--show 8]

Pairs the lines of each BEFORE/AFTER pair (same texts in the same order, e.g. the same
`--grammar-sample` and `--seed`) and prints the mean change of per-line accuracy in points
with its standard error over all paired lines, how many lines gained and lost more than 5
points, and the lines that changed most.
"""
import argparse
import json
import math

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("files", nargs="+")
parser.add_argument("--show", type=int, default=8)
args = parser.parse_args()
if len(args.files) % 2:
    parser.error("give BEFORE AFTER pairs")

changes = []
for before_path, after_path in zip(args.files[::2], args.files[1::2]):
    before = json.load(open(before_path))["lines"]
    after = json.load(open(after_path))["lines"]
    if [l["text"] for l in before] != [l["text"] for l in after]:
        raise SystemExit(f"{before_path} and {after_path} do not hold the same lines")
    changes += [(b["accuracy"], a["accuracy"], b["text"]) for b, a in zip(before, after)]

deltas = [100 * (a - b) for b, a, _ in changes]
n = len(deltas)
mean = sum(deltas) / n
se = math.sqrt(sum((d - mean) ** 2 for d in deltas) / (n - 1) / n) if n > 1 else float("nan")
print(f"{n} paired lines: mean change {mean:+.1f} points (standard error {se:.1f})")
print(f"gained > 5 points: {sum(d > 5 for d in deltas)}, lost > 5 points: {sum(d < -5 for d in deltas)}")
ranked = sorted(changes, key=lambda c: c[1] - c[0])
shown = ranked if 2 * args.show >= n else ranked[: args.show] + ranked[n - args.show :]
for b, a, text in shown:
    print(f"  {100 * b:5.1f} -> {100 * a:5.1f} %  {text}")
