#!/usr/bin/env python3
"""Session 53: a whole set's eval_generalization run with some of its lines replaced by a run of
only those lines (eval_generalization --lines, the same seeds), as one run's JSON: lines and
overall and per-category accuracy (means over lines, every line having the same number of trials).

Usage: results/session53/merge_lines.py WHOLE.json LINES.json OUT.json
"""
import json
import sys

whole, part, out = (json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3])
for line in part["lines"]:
    k = line["line"] - 1
    assert whole["lines"][k]["text"] == line["text"], line["text"]
    whole["lines"][k] = line
whole["overall_accuracy"] = sum(l["accuracy"] for l in whole["lines"]) / len(whole["lines"])
for category in whole["categories"]:
    scores = [l["accuracy"] for l in whole["lines"] if l["category"] == category]
    whole["categories"][category] = sum(scores) / len(scores)
whole["merged_lines_from"] = sys.argv[2]
json.dump(whole, open(out, "w"), indent=2)
print(f"{len(part['lines'])} lines replaced; overall {100 * whole['overall_accuracy']:.2f} %")
