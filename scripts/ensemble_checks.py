#!/usr/bin/env python3
"""Two checks behind README's "Session 27" figures.

    scripts/ensemble_checks.py vote ENSEMBLE.json MEMBER.json [MEMBER.json ...]
        The ensemble's accuracy against the per-line median of its members' accuracies (what a
        majority vote of the members could at best reach), from `eval_generalization --json`
        results on the same lines.

    /tmp/venv/bin/python scripts/ensemble_checks.py swaps
        MiniLM cosines between sequences and the same sequences with their counts swapped,
        through scripts/embed_numpy.py (agrees with the Rust embedder to 1e-7; needs numpy,
        safetensors and tokenizers<0.23, see its docstring).
"""
import json
import statistics
import sys

SWAPS = [
    ("go forward for 3 seconds then turn left for 2 seconds",
     "go forward for 2 seconds then turn left for 3 seconds"),
    ("rotate left for 4 seconds then stay in place for 2 seconds",
     "rotate left for 2 seconds then stay in place for 4 seconds"),
    ("walk ahead for 2 steps then move right for 3 steps",
     "walk ahead for 3 steps then move right for 2 steps"),
    ("go forward for 3 seconds", "go forward for 2 seconds"),
]


def accuracies(path):
    return {line["text"]: line["accuracy"] for line in json.load(open(path))["lines"]}


def vote(ensemble_path, member_paths):
    ensemble = accuracies(ensemble_path)
    members = [accuracies(p) for p in member_paths]
    median = statistics.mean(statistics.median(m[t] for m in members) for t in ensemble)
    print(f"ensemble {100 * statistics.mean(ensemble.values()):.2f} %, "
          f"per-line median of {len(members)} members {100 * median:.2f} %")


def swaps():
    sys.path.insert(0, "scripts")
    from embed_numpy import embed
    for a, b in SWAPS:
        print(f"{float(embed(a) @ embed(b)):.4f}  {a} | {b}")


if __name__ == "__main__":
    if sys.argv[1:2] == ["vote"] and len(sys.argv) >= 5:
        vote(sys.argv[2], sys.argv[3:])
    elif sys.argv[1:] == ["swaps"]:
        swaps()
    else:
        raise SystemExit(__doc__)
