#!/usr/bin/env python3
"""Where a transformer's wrong ticks lie, from `eval_generalization --trace FILE`.

Usage: scripts/trace_errors.py TRACE.csv [--slip-ticks 5]

Prints the judged and wrong ticks (any of the four heads differs from the oracle), the share
of wrong ticks in runs of at most --slip-ticks consecutive wrong ticks (slips) and in longer
runs (a wrong command held), and the wrong ticks per head.
"""
import argparse
import csv
import itertools

HEADS = ["x", "y", "turn", "stop"]

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("trace")
parser.add_argument("--slip-ticks", type=int, default=5)
args = parser.parse_args()

judged = wrong = in_slips = 0
per_head = dict.fromkeys(HEADS, 0)
with open(args.trace, newline="") as f:
    rows = csv.DictReader(f)
    for _, trial in itertools.groupby(rows, key=lambda r: (r["model"], r["line"], r["trial"])):
        run = 0
        for row in itertools.chain(trial, [None]):
            bad = [h for h in HEADS if row and row["target_" + h] != row["predicted_" + h]]
            if row:
                judged += 1
            if bad:
                run += 1
                wrong += 1
                for h in bad:
                    per_head[h] += 1
                continue
            if 0 < run <= args.slip_ticks:
                in_slips += run
            run = 0
print(f"{judged} ticks judged, {wrong} wrong ({100 * wrong / max(judged, 1):.1f} %)")
print(
    f"wrong ticks in runs of <= {args.slip_ticks}: {100 * in_slips / max(wrong, 1):.1f} %, "
    f"in longer runs: {100 * (wrong - in_slips) / max(wrong, 1):.1f} %"
)
print("wrong ticks per head: " + ", ".join(f"{h} {n}" for h, n in per_head.items()))
