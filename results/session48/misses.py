#!/usr/bin/env python3
"""The random falls a gated run keeps that the run with every switch gentle avoids: the
detector's misses. For each: the episode's first instruction and interruptions, each marked
gentle or abrupt, and the fall time here and without the gate.

Usage: results/session48/misses.py [FIRST LAST]   (grid shards, default 2 5)
"""
import json
import sys

first, last = (int(a) for a in sys.argv[1:3]) if len(sys.argv) > 2 else (2, 5)
prefix = "results/full_scale_s45_fast_ramp_ensemble45"


def falls(run):
    out = {}
    for shard in range(first, last + 1):
        for fall in json.load(open(f"{prefix}{run}/shard_{shard:02d}_of_64.json"))["falls"]:
            cell = fall["cell"]
            if cell["distribution"] == "random":
                key = (shard, cell["frequency"], cell["interruptions"], fall["index"])
                out[key] = fall["outcome"]
    return out


ungated, every_gentle, gated = falls(""), falls("_gentle05_t0"), falls("_gentle05_t0.005")
misses = {k: o for k, o in gated.items() if k not in every_gentle}
into_run = 0
for key, outcome in sorted(misses.items()):
    before = ungated.get(key, {}).get("fall_time")
    print(f"shard {key[0]} f={key[1]} n={key[2]} episode {key[3]}: fell at {outcome['fall_time']:.2f} s (without the gate: {before})")
    print(f"    first: {outcome['first_instruction']}")
    last_abrupt = None
    for interruption in outcome["interruptions"]:
        how = f"gently, {interruption['gentle_ticks']} ticks" if interruption["gentle"] else "abruptly"
        print(f"    {interruption['time']:.2f} s {interruption['text']} ({how})")
        if not interruption["gentle"]:
            last_abrupt = interruption["text"]
    words = (last_abrupt or "").split()
    into_run += any(w in ("run", "sprint", "jog") for w in words)
print(f"{len(misses)} of {len(gated)} random falls at 0.005 are avoided when every switch is gentle;")
print(f"in {into_run} of them an abrupt switch went to an instruction that runs (run, sprint, jog)")
