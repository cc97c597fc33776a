#!/usr/bin/env python3
"""Per-category accuracy of one model over the paraphrase sets given, and over the unseen ones.

Usage: results/session42/summary.py JSON...   (eval_generalization --json files, one per set)
Every line counts once: a category's figure is the mean of its lines' accuracies.
"""
import json
import sys
from collections import defaultdict

UNSEEN = ("heldout", "fresh34", "fresh40", "fresh41", "fresh42", "fresh43", "fresh44", "fresh45", "fresh46", "fresh48", "fresh51", "fresh52", "fresh52b", "fresh53", "fresh53c")
groups = {"all": defaultdict(list), "unseen": defaultdict(list)}
for path in sys.argv[1:]:
    data = json.load(open(path))
    unseen = any(f"_{name}" in data["commands"] for name in UNSEEN)
    print(f"{data['commands']:50s} {100 * data['overall_accuracy']:6.2f} %")
    for line in data["lines"]:
        for group in ["all"] + (["unseen"] if unseen else []):
            groups[group][line["category"]].append(line["accuracy"])
            groups[group]["overall"].append(line["accuracy"])
for group, categories in groups.items():
    figures = ", ".join(
        f"{name} {100 * sum(v) / len(v):.2f} % ({len(v)})" for name, v in sorted(categories.items())
    )
    print(f"{group}: {figures}")
