#!/usr/bin/env python3
"""Session 53: a file of written training wordings from helpers' raw files
(results/session53/written53_raw_NAME.jsonl; prompts in prompts.md): every line kept but those
that repeat a line of an evaluation set (assets/language/paraphrases*.jsonl), of an earlier
written file (assets/language/written*.jsonl but OUT), or an earlier line, after lower case and
without punctuation. Canonical instructions are checked by distill_instructions, which rejects
one outside the grammar.

Usage (from the repository root):
  results/session53/written53_dedup.py written53 people context pairs
  results/session53/written53_dedup.py written53b week scenes
  RAW=results/session57/written57_raw results/session53/written53_dedup.py written57 single pairs
"""
import glob
import os
import json
import re
import sys

out, names = sys.argv[1], sys.argv[2:]


def norm(text):
    return re.sub(r"[^a-z0-9 ]", "", text.lower()).strip()


files = glob.glob("assets/language/paraphrases*.jsonl") + [
    f for f in glob.glob("assets/language/written*.jsonl") if not f.endswith(f"/{out}.jsonl")]
seen = {norm(json.loads(l)["text"]) for f in files for l in open(f) if l.strip()}
kept, dropped = [], 0
for name in names:
    for line in open(f"{os.environ.get('RAW', 'results/session53/written53_raw')}_{name}.jsonl"):
        if not line.strip():
            continue
        d = json.loads(line)
        if norm(d["text"]) in seen:
            dropped += 1
            continue
        seen.add(norm(d["text"]))
        kept.append(json.dumps({"text": d["text"], "canonical": d["canonical"]}))
open(f"assets/language/{out}.jsonl", "w").write("\n".join(kept) + "\n")
print(f"{out}: kept {len(kept)}, dropped {dropped}")
