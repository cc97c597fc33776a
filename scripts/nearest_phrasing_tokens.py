#!/usr/bin/env python3
"""Would a reader of MiniLM's token states separate the primitive paraphrases better than its
sentence embedding?

For every line of the given paraphrase files whose canonical instruction is a bare primitive,
finds the taught phrasing (the grammar's, `augment`'s extra ones and `paraphrase`'s wide ones)
nearest to it under two similarities of all-MiniLM-L6-v2's last-layer token states:

- `sentence`: cosine of the mean-pooled states, the sentence embedding the transformer reads;
- `tokens`: greedy token matching (BERTScore's F1 without idf weights): each token of one text
  is matched to its most similar token of the other, over the tokens between [CLS] and [SEP].

and counts the lines whose nearest phrasing is their own primitive's: the accuracy of a
1-nearest-neighbour reader, a rough bound on what an encoder of that representation can tell
apart. Runs the model in numpy (`scripts/embed_numpy.py`, same requirements).

    /tmp/venv/bin/python scripts/nearest_phrasing_tokens.py --json out.json \
        assets/language/paraphrases.jsonl assets/language/paraphrases_heldout.jsonl
"""

import argparse
import json

import numpy as np

import embed_numpy
from nearest_phrasing import phrasing_table, primitive_queries


def unit(rows):
    return rows / np.linalg.norm(rows, axis=-1, keepdims=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="+", help="paraphrase sets (JSON Lines text, canonical)")
    parser.add_argument("--json", help="write the totals and lines here")
    parser.add_argument("--lines", action="store_true", help="print every line's nearest phrasings")
    args = parser.parse_args()

    tables = [
        ("crates/behavior/src/grammar.rs", "pub fn phrasings"),
        ("crates/behavior/src/augment.rs", "pub fn extra_phrasings"),
        ("crates/behavior/src/paraphrase.rs", "pub fn wide_phrasings"),
    ]
    pool = [pair for path, function in tables for pair in phrasing_table(open(path).read(), function)]
    queries = primitive_queries(args.files)
    texts = {p for p, _ in pool} | {t for _, t, _ in queries}
    states = {t: embed_numpy.token_states(t) for t in texts}
    inner = {t: unit(s[1:-1]) for t, s in states.items()}
    sentence = {t: unit(s.mean(0)) for t, s in states.items()}

    def token_match(a, b):
        similarity = inner[a] @ inner[b].T
        recall, precision = similarity.max(1).mean(), similarity.max(0).mean()
        return 2 * recall * precision / (recall + precision)

    similarities = {"sentence": lambda a, b: float(sentence[a] @ sentence[b]), "tokens": token_match}
    totals = {}
    lines = []
    for path, text, canonical in queries:
        entry = {"file": path, "text": text, "canonical": canonical}
        for name, similarity in similarities.items():
            nearest, primitive = max(pool, key=lambda p: similarity(text, p[0]))
            entry[name] = {"nearest_phrasing": nearest, "right": primitive == canonical}
            count = totals.setdefault(path, {}).setdefault(name, [0, 0])
            count[0] += primitive == canonical
            count[1] += 1
        lines.append(entry)
        if args.lines:
            print(f"{text!r}: " + ", ".join(f"{n} -> {entry[n]['nearest_phrasing']!r}" for n in similarities))
    for path, counts in totals.items():
        print(path + ": " + ", ".join(f"{n} {r} of {t}" for n, (r, t) in counts.items()))
    print(f"{len(pool)} phrasings in the pool")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"pool_phrasings": len(pool), "files": totals, "lines": lines}, out, indent=1)


if __name__ == "__main__":
    main()
