"""Checks a blind-written paraphrase set without printing its lines: JSON and canonical forms
(by read_clauses, which rejects a canonical outside the grammar), counts per category, lines
already in the grammar (printed: they are to be rewritten), repeats of a committed set's line
(after lower case and without punctuation) and repeats within the set.

Usage: python3 results/session53/check_set.py DRAFT.jsonl READINGS.json
(READINGS.json from read_clauses --commands DRAFT.jsonl)."""
import glob
import json
import re
import sys
from collections import Counter

draft, readings = sys.argv[1], sys.argv[2]


def key(text):
    return re.sub(r"[^a-z0-9 ]", "", text.lower()).strip()


rows = [json.loads(line) for line in open(draft) if line.strip()]
report = json.load(open(readings))
print(f"{len(rows)} lines; categories", dict(Counter(l["category"] for l in report["lines"])))
for line in report["lines"]:
    if line["in_grammar_as_typed"] or line["in_grammar_read"]:
        print("in the grammar:", line["text"], "->", line["canonical"])
committed = {}
for path in glob.glob("assets/language/*.jsonl"):
    if path == draft:
        continue
    for line in open(path):
        if line.strip():
            committed.setdefault(key(json.loads(line)["text"]), path)
repeats = [(r["text"], committed[key(r["text"])]) for r in rows if key(r["text"]) in committed]
print(f"{len(repeats)} repeat a committed line:", [path for _, path in repeats])
within = sum(n - 1 for n in Counter(key(r["text"]) for r in rows).values() if n > 1)
print(f"{within} repeats within the set")
