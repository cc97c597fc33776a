#!/usr/bin/env python3
"""Session 44: how far apart the order-aware embedding puts a mixed-direction parallel command
and its opposite, beside a ramp-weighted alternative to the half difference.

`Pooling::MeanAndHalfDifference` (crates/language/src/bert.rs) re-implemented over
scripts/embed_numpy.py's token states: the mean block beside the difference of the halves'
means, each of unit norm, over sqrt(2). The ramp variant weighs the tokens linearly from +1 to
-1 instead of splitting them in halves. Prints cosines of the whole embedding and of its
second block for pairs of wordings.

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install numpy safetensors "tokenizers<0.23"
    MODEL=.deps/models/all-MiniLM-L6-v2 /tmp/venv/bin/python results/session44/binding.py
"""
import importlib.util
import os

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "embed_numpy", os.path.join(here, "..", "..", "scripts", "embed_numpy.py")
)
embed_numpy = importlib.util.module_from_spec(spec)
spec.loader.exec_module(embed_numpy)


def unit(v):
    return v / np.linalg.norm(v)


def order_aware(text, ramp):
    states = embed_numpy.token_states(text)
    n = len(states)
    if ramp:
        difference = (np.linspace(1, -1, n)[:, None] * states).mean(0)
    else:
        difference = states[: (n + 1) // 2].mean(0) - states[n // 2 :].mean(0)
    return np.concatenate([unit(states.mean(0)), unit(difference)]) / np.sqrt(2)


PAIRS = [
    ("slide right and turn left at the same time", "slide left and turn right at the same time"),
    ("step right and turn left at the same time", "step left and turn right at the same time"),
    ("step right and turn left at the same time", "turn right and step left at the same time"),
    ("step right while turning left", "step left while turning right"),
    ("step right while turning left", "turn right while stepping left"),
    (
        "go forward for 3 seconds then turn left for 2 seconds",
        "go forward for 2 seconds then turn left for 3 seconds",
    ),
]
for a, b in PAIRS:
    figures = []
    for name, ramp in (("half", False), ("ramp", True)):
        ea, eb = order_aware(a, ramp), order_aware(b, ramp)
        figures.append(f"{name} {ea @ eb:.4f} (second block {unit(ea[384:]) @ unit(eb[384:]):.3f})")
    print(f"{' | '.join(figures)} | {a!r} ~ {b!r}")
