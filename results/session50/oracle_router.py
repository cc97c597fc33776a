#!/usr/bin/env python3
"""Session 50: what a perfect single-or-composition router would score over the ten unseen
paraphrase sets: every composition line read by a composition expert, every other line by the
default (ensemble45), from the per-line accuracies already measured (no new runs).

Usage: results/session50/oracle_router.py
"""
import json
import os
from collections import defaultdict

UNSEEN = ("heldout", "fresh34", "fresh40", "fresh41", "fresh42", "fresh43", "fresh44",
          "fresh45", "fresh46", "fresh48")
RESULTS = {
    "ensemble45": ["assets/behavior/ensemble45/generalization_{}.json",
                   "results/session46/generalization_{}_ensemble45.json",
                   "results/session48/generalization_{}_ensemble45.json"],
    "curved46": ["results/session46/generalization_{}_curved46.json",
                 "results/session48/generalization_{}_curved46.json"],
    "single49": ["results/session49/generalization_{}_single49.json"],
}


def lines(model, name):
    path = next(p.format(name) for p in RESULTS[model] if os.path.exists(p.format(name)))
    return {line["text"]: line for line in json.load(open(path))["lines"]}


for expert in ("curved46", "single49"):
    by_category = defaultdict(list)
    for name in UNSEEN:
        default, composition = lines("ensemble45", name), lines(expert, name)
        for text, line in default.items():
            reader = composition if line["category"] == "Composition" else default
            by_category[line["category"]].append(reader[text]["accuracy"])
    figures = ", ".join(f"{c} {100 * sum(v) / len(v):.2f} % ({len(v)})"
                        for c, v in sorted(by_category.items()))
    print(f"compositions read by {expert}: {figures}")
