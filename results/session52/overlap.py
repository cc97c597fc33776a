#!/usr/bin/env python3
"""Session 52: how near each paraphrase set's lines are to the written training wordings
(assets/language/written52.jsonl): per set, the mean over its lines of the best token Jaccard
similarity to any training line, and how many lines reach 0.6 and 0.8. Prints counts only.

Usage: results/session52/overlap.py   (from the repository root)
"""
import glob
import json
import re


def tokens(text):
    return set(re.findall(r"[a-z0-9']+", text.lower()))


train = [tokens(json.loads(l)["text"]) for l in open("assets/language/written52.jsonl")]
for path in sorted(glob.glob("assets/language/paraphrases*.jsonl")):
    lines = [tokens(json.loads(l)["text"]) for l in open(path) if l.strip()]
    best = [max(len(x & t) / len(x | t) for t in train) for x in lines]
    name = path.split("/")[-1][len("paraphrases"):-len(".jsonl")].lstrip("_") or "dev"
    print(f"{name:8s} {len(lines):3d} lines: mean best Jaccard {sum(best) / len(best):.2f}, "
          f">= 0.6: {sum(b >= 0.6 for b in best)}, >= 0.8: {sum(b >= 0.8 for b in best)}")
