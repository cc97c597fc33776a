#!/usr/bin/env python3
"""How far the sentence embedding alone separates the primitives of paraphrase sets.

For every line of the given paraphrase files whose canonical instruction is a bare primitive,
finds the phrasing the transformer was trained on (the grammar's phrasings and the extra ones
of `crates/behavior/src/augment.rs`) with the highest cosine similarity to the line's
embedding, and counts the lines whose nearest phrasing belongs to the right primitive. This is
the accuracy of a 1-nearest-neighbour reader of the embedding: a paraphrase that lands nearer
another primitive's phrasing is one the embedder itself confuses.

Embeddings come from the `embed` example (build it first: `cargo build --release --examples`),
or from another embedder command given as `--embed` (`scripts/embed_numpy.py`).
Prints one line per paraphrase and writes the totals and lines as JSON to --json.

    python3 scripts/nearest_phrasing.py --json out.json \
        assets/language/paraphrases.jsonl assets/language/paraphrases_heldout.jsonl
"""

import argparse
import json
import math
import re
import shlex
import subprocess
import sys

PRIMITIVES = {
    "Stop": "stop",
    "WalkForward": "walk forward",
    "WalkBackward": "walk backward",
    "StepLeft": "step left",
    "StepRight": "step right",
    "TurnLeft": "turn left",
    "TurnRight": "turn right",
    "RunForward": "run forward",
}


def phrasing_table(source, function):
    """(phrasing, canonical primitive) pairs of the `match` in `function` of a Rust source."""
    body = source[source.index(function):]
    body = body[: body.index("\n    }\n")]
    pairs = []
    for arm in re.finditer(r"(?:Self|Primitive)::(\w+) => &\[(.*?)\]", body, re.S):
        if arm.group(1) not in PRIMITIVES:
            continue
        for phrasing in re.findall(r'"([^"]+)"', arm.group(2)):
            pairs.append((phrasing, PRIMITIVES[arm.group(1)]))
    return pairs


def primitive_queries(paths):
    """(file, text, canonical) of every line of the paraphrase files whose canonical
    instruction is a bare primitive."""
    queries = []
    for path in paths:
        for line in open(path):
            if line.strip():
                entry = json.loads(line)
                if entry["canonical"] in PRIMITIVES.values():
                    queries.append((path, entry["text"], entry["canonical"]))
    return queries


def cosine(a, b):
    dot = sum(x * y for x, y in zip(a, b))
    return dot / math.sqrt(sum(x * x for x in a) * sum(y * y for y in b))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="+", help="paraphrase sets (JSON Lines text, canonical)")
    parser.add_argument(
        "--embed",
        default="target/release/examples/embed",
        help="embedder command (JSON Lines in and out), e.g. \"python3 scripts/embed_numpy.py\"",
    )
    parser.add_argument("--json", help="write the totals and lines here")
    args = parser.parse_args()

    grammar = open("crates/behavior/src/grammar.rs").read()
    augment = open("crates/behavior/src/augment.rs").read()
    pool = phrasing_table(grammar, "pub fn phrasings") + phrasing_table(
        augment, "pub fn extra_phrasings"
    )
    queries = primitive_queries(args.files)
    texts = sorted({p for p, _ in pool} | {t for _, t, _ in queries})
    embedded = subprocess.run(
        shlex.split(args.embed),
        input="\n".join(json.dumps({"text": t}) for t in texts),
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    embedding = {}
    for line in embedded.splitlines():
        entry = json.loads(line)
        embedding[entry["text"]] = entry["embedding"]

    lines = []
    totals = {}
    for path, text, canonical in queries:
        nearest, primitive = max(pool, key=lambda p: cosine(embedding[text], embedding[p[0]]))
        right = primitive == canonical
        similarity = cosine(embedding[text], embedding[nearest])
        lines.append(
            {
                "file": path,
                "text": text,
                "canonical": canonical,
                "nearest_phrasing": nearest,
                "nearest_primitive": primitive,
                "cosine": round(similarity, 4),
                "right": right,
            }
        )
        count = totals.setdefault(path, [0, 0])
        count[0] += right
        count[1] += 1
        print(f"{'right' if right else 'WRONG'}  {text!r} -> {nearest!r} ({primitive}, {similarity:.3f})")
    for path, (right, total) in totals.items():
        print(f"{path}: {right} of {total} primitive lines nearest a phrasing of their primitive")
    print(f"{len(pool)} phrasings in the pool", file=sys.stderr)
    if args.json:
        summary = {
            "pool_phrasings": len(pool),
            "files": {p: {"right": r, "lines": n, "share": r / n} for p, (r, n) in totals.items()},
            "lines": lines,
        }
        with open(args.json, "w") as out:
            json.dump(summary, out, indent=1)


if __name__ == "__main__":
    main()
