#!/usr/bin/env python3
"""Session 52: every paraphrase set read in its reading form (reading.sh) against session 51's
reading (compositions clause by clause, everything else as typed; results/session51/clauses.sh,
and results/session52/baseline.sh for fresh52), line by line, and against the whole-sentence
reading of fresh52. Per set and per group: accuracy per category, overall, and the paired gain
per line with its standard error; and that every line whose reading did not change scores the
same (the reading forms from readings.sh).

With a candidate's name (results/session52/candidate.sh NAME ...), the candidate against the
default's reading-form runs instead (both read in the reading form), dev52 included.

Usage: results/session52/compare.py [NAME]   (from the repository root)
"""
import json
import math
import os
import sys

CANDIDATE = sys.argv[1] if len(sys.argv) > 1 else None

UNSEEN51 = ["fresh51", "fresh48", "fresh46", "fresh45", "fresh44", "fresh43", "fresh42",
            "heldout", "fresh34", "fresh40", "fresh41"]
DEV = ["dev", "dev2", "dev3", "dev4"]
CATEGORIES = ["Primitive", "Constrained", "Composition"]


def load(path):
    return json.load(open(path))["lines"] if os.path.exists(path) else None


def before(s):
    if CANDIDATE:
        return load(f"results/session52/generalization_{s}_reading52.json")
    if s in ("fresh52",):
        return load(f"results/session52/generalization_{s}_clauses51.json")
    if s == "dev52":
        return None
    return load(f"results/session51/generalization_{s}_clauses51.json")


def after(s):
    return load(f"results/session52/generalization_{s}_{CANDIDATE or 'reading52'}.json")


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


def group(name, sets):
    bs, as_ = [], []
    for s in sets:
        b, a = before(s), after(s)
        if a is None or b is None:
            print(f"{name}: {s} missing")
            return
        bs += b
        as_ += a
    m, se = paired(bs, as_)
    print(f"{name} ({len(as_)} lines): {fmt(summary(bs))} -> {fmt(summary(as_))}; "
          f"{m:+.2f} points per line (standard error {se:.2f})")


READ = {l["text"]: l for l in json.load(open("results/session52/readings_all.json"))["lines"]}
unchanged, unchanged_differ = 0, 0
for s in ["fresh52", "dev52"] + UNSEEN51 + DEV:
    a = after(s)
    if a is None:
        print(f"{s}: not run yet")
        continue
    b = before(s)
    if b is None:
        print(f"{s:8s} {len(a):3d} lines: {fmt(summary(a))}")
        continue
    for x, y in zip(b, a):
        assert x["text"] == y["text"]
        if READ[y["text"]]["reading_form"] == y["text"] and x.get("read_as") == y.get("read_as"):
            unchanged += 1
            unchanged_differ += x["accuracy"] != y["accuracy"]
    m, se = paired(b, a)
    print(f"{s:8s} {len(a):3d} lines: {fmt(summary(b))} -> {fmt(summary(a))}; {m:+.2f} ({se:.2f})")
whole = None if CANDIDATE else load("results/session52/generalization_fresh52_ensemble45.json")
if whole and after("fresh52"):
    m, se = paired(whole, after("fresh52"))
    print(f"fresh52 read whole: {fmt(summary(whole))}; reading form {m:+.2f} points per line ({se:.2f})")
if not CANDIDATE:
    print(f"lines whose reading did not change: {unchanged}, {unchanged_differ} score differently")
group("the eleven unseen sets of session 51", UNSEEN51)
group("all twelve unseen sets", UNSEEN51 + ["fresh52"])
group("the four development sets of session 51", DEV)
group("all sixteen sets but dev52", UNSEEN51 + ["fresh52"] + DEV)
if CANDIDATE:
    group("all seventeen sets", UNSEEN51 + ["fresh52"] + DEV + ["dev52"])
