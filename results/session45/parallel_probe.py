#!/usr/bin/env python3
"""Session 45: does the order-aware embedding say which direction goes with which verb?

A linear readout (ridge regression onto one-hot classes, closed form) of the side-step class
(right / none / left) and the turn class (right / none / left) from the embedding alone, fitted
on the paraphrase generator's wordings of parallel instructions and read on
  - the generator's wordings held out (every fifth one), and
  - hand-written lines none of it was fitted on (their `canonical` gives the classes).
If the readout is right on the hand-written mixed-direction lines where the transformer is
wrong, the embedding holds the binding and the transformer's encoder did not learn to read it.

Usage: parallel_probe.py WORDINGS.jsonl NOVEL.jsonl EMBEDDINGS.jsonl
  WORDINGS and NOVEL are {"text", "canonical"} lines (examples/paraphrase.rs writes the first),
  EMBEDDINGS the `embed --order-aware-pooling` output of both. Needs numpy (see
  scripts/embed_numpy.py for a virtual environment).
"""
import json
import sys

import numpy as np

SIDE = {"step right": 0, "step left": 2}
TURN = {"turning right": 0, "turning left": 2}


def classes(canonical):
    """(side-step, turn) class indices of a parallel canonical instruction, 1 for none."""
    side = next((c for phrase, c in SIDE.items() if phrase in canonical), 1)
    turn = next((c for phrase, c in TURN.items() if phrase in canonical), 1)
    return side, turn


def read(path):
    return [json.loads(line) for line in open(path) if line.strip()]


def ridge(features, labels, strength):
    """A function giving the argmax class of the fitted linear readout."""
    with_bias = np.hstack([features, np.ones((len(features), 1))])
    targets = np.eye(3)[labels]
    weights = np.linalg.solve(
        with_bias.T @ with_bias + strength * np.eye(with_bias.shape[1]), with_bias.T @ targets
    )
    return lambda x: (np.hstack([x, np.ones((len(x), 1))]) @ weights).argmax(1)


def main():
    wordings, novel = read(sys.argv[1]), read(sys.argv[2])
    embedding = {line["text"]: np.array(line["embedding"]) for line in read(sys.argv[3])}
    width = len(next(iter(embedding.values())))
    x = np.array([embedding[w["text"]] for w in wordings])
    y = np.array([classes(w["canonical"]) for w in wordings])
    x_novel = np.array([embedding[n["text"]] for n in novel])
    y_novel = np.array([classes(n["canonical"]) for n in novel])
    held = np.arange(len(wordings)) % 5 == 0
    print(f"{len(wordings)} wordings ({held.sum()} held out), {len(novel)} novel lines, {width}-d")
    for name, block in (("mean block", slice(0, width // 2)), ("whole embedding", slice(0, width))):
        for strength in (0.1, 1.0):
            fits = [ridge(x[~held][:, block], y[~held, part], strength) for part in (0, 1)]
            held_right = [np.mean(f(x[held][:, block]) == y[held, p]) for p, f in enumerate(fits)]
            novel_read = np.stack([f(x_novel[:, block]) for f in fits], 1)
            novel_right = (novel_read == y_novel).mean(0)
            both = np.mean((novel_read == y_novel).all(1))
            print(
                f"{name:15s} ridge {strength:3}: held-out side {held_right[0]:.3f} turn "
                f"{held_right[1]:.3f} | novel side {novel_right[0]:.3f} turn {novel_right[1]:.3f} "
                f"both {both:.3f}"
            )
            if name == "whole embedding" and strength == 1.0:
                words = {0: "right", 1: "none", 2: "left"}
                for line, read_out, truth in zip(novel, novel_read, y_novel):
                    mark = "ok " if (read_out == truth).all() else "BAD"
                    print(
                        f"  {mark} reads side {words[read_out[0]]:5s} turn {words[read_out[1]]:5s}"
                        f"  {line['text']!r}"
                    )


if __name__ == "__main__":
    main()
