#!/usr/bin/env python3
"""Session 52: the README's per-set table: overall / primitives per set for session 51's reading
(ensemble45, compositions clause by clause; for fresh52b, written after that code had changed,
the text as typed instead), the reading form (ensemble45) and the written
paraphrases' student (written52), all closed loop, 8 trials.

Usage: results/session52/table.py   (from the repository root)
"""
import json
import os

SETS = ["fresh52b", "fresh52", "fresh51", "fresh48", "fresh46", "fresh45", "fresh44", "fresh43", "fresh42",
        "heldout", "fresh34", "fresh40", "fresh41", "dev", "dev2", "dev3", "dev4", "dev52"]


def cell(path):
    if not os.path.exists(path):
        return "-"
    lines = json.load(open(path))["lines"]
    prim = [l["accuracy"] for l in lines if l["category"] == "Primitive"]
    overall = 100 * sum(l["accuracy"] for l in lines) / len(lines)
    return f"{overall:.2f} / {100 * sum(prim) / len(prim):.2f} %"


print("| set | session 51's reading (`ensemble45`) | reading form (`ensemble45`) | reading form (`written52`) |")
print("|---|---|---|---|")
for s in SETS:
    before = {"fresh52": "results/session52/generalization_fresh52_clauses51.json",
              "fresh52b": "results/session52/generalization_fresh52b_ensemble45.json"}.get(
        s, f"results/session51/generalization_{s}_clauses51.json")
    name = {"dev": "`paraphrases`", "fresh52b": "`fresh52b` (read as typed in the first column)"}.get(
        s, f"`{s}`")
    print(f"| {name} | {cell(before)} | {cell(f'results/session52/generalization_{s}_reading52.json')} "
          f"| {cell(f'results/session52/generalization_{s}_written52.json')} |")
