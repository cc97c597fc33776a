#!/usr/bin/env python3
"""Session 52: assets/language/written52.jsonl from the two helpers' raw files
(results/session52/written52_raw_{a,b}.jsonl): every line kept but those that repeat a line of an
evaluation set (assets/language/paraphrases*.jsonl) or an earlier line, after lower case and
without punctuation, and any whose canonical is not a single instruction of the grammar.

Usage: results/session52/written_dedup.py   (from the repository root)
"""
import glob
import json
import re

PRIMITIVES = ["stop", "walk forward", "walk backward", "step left", "step right", "turn left",
              "turn right", "run forward"]
SINGLES = set(PRIMITIVES) | {
    f"{p} for {n} {unit}{'s' if n > 1 else ''}"
    for p in PRIMITIVES for n in range(1, 7) for unit in ("second", "step")}


def norm(text):
    return re.sub(r"[^a-z0-9 ]", "", text.lower()).strip()


seen = {norm(json.loads(l)["text"]) for f in glob.glob("assets/language/paraphrases*.jsonl")
        for l in open(f) if l.strip()}
kept, dropped = [], 0
for f in ("results/session52/written52_raw_a.jsonl", "results/session52/written52_raw_b.jsonl"):
    for line in open(f):
        d = json.loads(line)
        if d["canonical"] not in SINGLES or norm(d["text"]) in seen:
            dropped += 1
            continue
        seen.add(norm(d["text"]))
        kept.append(json.dumps({"text": d["text"], "canonical": d["canonical"]}))
open("assets/language/written52.jsonl", "w").write("\n".join(kept) + "\n")
print(f"kept {len(kept)}, dropped {dropped}")
