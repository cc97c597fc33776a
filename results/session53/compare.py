#!/usr/bin/env python3
"""Session 53: one transformer's closed-loop runs against another's, line by line (both read in
the reading form, eval_generalization --read-clauses, 8 trials; results/session52/candidate.sh).
Per set and per group: accuracy per category, overall, and the paired gain per line with its
standard error. The rule sets of results/session53/written.sh first (dev53, dev52, the twelve
unseen sets of session 52), then the blind test sets (fresh52b, fresh53, fresh53c) and the rest.

A run NAME of set S is results/session59/, session58/, session57/, session56/, session54/ or
session53/generalization_S_NAME.json, else session 52's. Session 57 added its development set
dev57 and its blind test set fresh57; session 58 dev58 and fresh58; session 59 dev59, dev59b and fresh59.

Usage: results/session53/compare.py BEFORE AFTER   (e.g. written52 written53)
"""
import json
import math
import os
import sys

BEFORE, AFTER = sys.argv[1], sys.argv[2]
UNSEEN = ["fresh51", "fresh48", "fresh46", "fresh45", "fresh44", "fresh43", "fresh42",
          "heldout", "fresh34", "fresh40", "fresh41", "fresh52"]
DEV = ["dev", "dev2", "dev3", "dev4"]
TEST = ["fresh52b", "fresh53", "fresh53c"]
CATEGORIES = ["Primitive", "Constrained", "Composition"]


def load(s, name):
    for session in ("session59", "session58", "session57", "session56", "session54", "session53", "session52"):
        path = f"results/{session}/generalization_{s}_{name}.json"
        if os.path.exists(path):
            return json.load(open(path))["lines"]
    return None


def summary(lines):
    out = {}
    for c in CATEGORIES:
        v = [l["accuracy"] for l in lines if l["category"] == c]
        out[c] = 100 * sum(v) / len(v) if v else float("nan")
    out["overall"] = 100 * sum(l["accuracy"] for l in lines) / len(lines)
    return out


def fmt(s):
    return (f"{s['overall']:6.2f} % (prim {s['Primitive']:6.2f}, constr {s['Constrained']:6.2f}, "
            f"comp {s['Composition']:6.2f})")


def paired(b, a):
    d = [100 * (y["accuracy"] - x["accuracy"]) for x, y in zip(b, a)]
    m = sum(d) / len(d)
    se = math.sqrt(sum((x - m) ** 2 for x in d) / (len(d) - 1) / len(d)) if len(d) > 1 else 0
    return m, se


def compare(name, sets):
    bs, as_ = [], []
    for s in sets:
        b, a = load(s, BEFORE), load(s, AFTER)
        if a is None or b is None:
            print(f"{name}: {s} not run yet")
            return
        for x, y in zip(b, a):
            assert x["text"] == y["text"], s
        bs += b
        as_ += a
    m, se = paired(bs, as_)
    print(f"{name} ({len(as_)} lines): {fmt(summary(bs))} -> {fmt(summary(as_))}; "
          f"{m:+.2f} points per line (standard error {se:.2f})")


print(f"{BEFORE} -> {AFTER}")
for s in ["dev59b", "dev59", "dev58", "dev57", "dev53", "dev52"] + UNSEEN + TEST + ["fresh57", "fresh58", "fresh59"] + DEV:
    compare(f"{s:8s}", [s])
compare("the twelve unseen sets", UNSEEN)
run = [s for s in UNSEEN if load(s, BEFORE) is not None and load(s, AFTER) is not None]
if 0 < len(run) < len(UNSEEN):
    compare(f"the {len(run)} unseen sets run so far ({', '.join(run)})", run)
compare("the blind test sets", TEST)
compare("the fifteen unseen sets", UNSEEN + TEST)
compare("the four test sets (fresh57 and the three above)", TEST + ["fresh57"])
compare("the five test sets (fresh58 and the four above)", TEST + ["fresh57", "fresh58"])
compare("the six test sets (fresh59 and the five above)", TEST + ["fresh57", "fresh58", "fresh59"])
compare("the development sets of sessions 52-58", ["dev52", "dev53", "dev57", "dev58"])
compare("the development sets of sessions 52-59", ["dev52", "dev53", "dev57", "dev58", "dev59"])
compare("the development sets of sessions 52-59 and dev59b", ["dev52", "dev53", "dev57", "dev58", "dev59", "dev59b"])
compare("all twenty-one sets", UNSEEN + TEST + DEV + ["dev52", "dev53"])
