#!/usr/bin/env python3
"""Lines of the paraphrase sets that contain a phrasing of two or more words from the training
banks (`wide_phrasings`, `broad_phrasings` in crates/behavior/src/paraphrase.rs), i.e. lines
whose verb phrase the distilled encoders were taught.

Usage: results/session41/bank_overlap.py [SET ...]   (default: heldout fresh34 fresh40 fresh41)
"""
import json
import re
import sys

source = open("crates/behavior/src/paraphrase.rs").read()


def literals(start, end):
    body = source[source.index(start) : source.index(end)]
    return set(re.findall(r'^\s*"([^"]*)",?\s*$', body, re.M))


wide = literals("pub fn wide_phrasings", "pub fn broad_phrasings")
broad = literals("pub fn broad_phrasings", "pub enum Vocabulary")
for name in sys.argv[1:] or ["heldout", "fresh34", "fresh40", "fresh41"]:
    lines = [json.loads(l)["text"].lower() for l in open(f"assets/language/paraphrases_{name}.jsonl")]
    hits = [
        (text, phrase, "wide" if phrase in wide else "broad")
        for text in lines
        for phrase in sorted(wide | broad)
        if len(phrase.split()) >= 2 and re.search(r"\b" + re.escape(phrase) + r"\b", text)
    ]
    print(f"{name}: {len({h[0] for h in hits})} of {len(lines)} lines hold a bank phrasing")
    for text, phrase, bank in hits:
        print(f"    {text!r}: {phrase!r} ({bank})")
