#!/usr/bin/env python3
"""Session 53: assets/language/paraphrases_fresh53.jsonl from the blind draft
(results/session53/fresh53_draft.jsonl). The 8 draft lines listed in fresh53_replace.json (in
the grammar as typed or in their reading form, or repeating a line of written52, the training
wordings) are replaced by the first of three blind candidates (fresh53_candidates.jsonl) that is
not in the grammar and repeats no committed line and no draft line. READINGS.json is
read_clauses --commands fresh53_candidates.jsonl (only its in_grammar fields are used).

Usage: results/session53/fresh53_select.py READINGS.json [SET DIR]   (from the repository root,
before the set was committed; SET fresh53 and DIR results/session53 unless given: session 57
chose fresh57's replacements with SET fresh57 and DIR results/session57, its files named alike,
its line numbers counted from 1)
"""
import glob
import json
import re
import sys


def key(text):
    return re.sub(r"[^a-z0-9 ]", "", text.lower()).strip()


name, here = (sys.argv[2], sys.argv[3]) if len(sys.argv) > 3 else ("fresh53", "results/session53")
committed = {key(json.loads(l)["text"]) for p in glob.glob("assets/language/*.jsonl")
             if not p.endswith(f"{name}.jsonl") for l in open(p) if l.strip()}
candidates = [json.loads(l) for l in open(f"{here}/{name}_candidates.jsonl") if l.strip()]
readings = json.load(open(sys.argv[1]))["lines"]
rows = [json.loads(l) for l in open(f"{here}/{name}_draft.jsonl") if l.strip()]
own = {key(r["text"]) for r in rows}
chosen = {}
for candidate, reading in zip(candidates, readings):
    fresh = not (reading["in_grammar_as_typed"] or reading["in_grammar_read"])
    new = key(candidate["text"]) not in committed | own
    if fresh and new and candidate["line"] not in chosen:
        chosen[candidate["line"]] = candidate["text"]
for entry in json.load(open(f"{here}/{name}_replace.json")):
    rows[entry["line"] - 1]["text"] = chosen[entry["line"]]
with open(f"assets/language/paraphrases_{name}.jsonl", "w") as out:
    for r in rows:
        out.write(json.dumps({"text": r["text"], "canonical": r["canonical"]}) + "\n")
print(f"{len(chosen)} lines replaced")
