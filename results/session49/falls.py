#!/usr/bin/env python3
"""Falls and gentle share of fast_ramp gate runs on some grid shards, per distribution, and for
each run's random falls whether the interruptions before them were switched gently or made
gentle by the monitor.

Usage: results/session49/falls.py FIRST LAST SUFFIX...   (run folders
results/full_scale_s45_fast_ramp_ensemble45SUFFIX; "" for the run without a gate)
"""
import json
import sys

prefix = "results/full_scale_s45_fast_ramp_ensemble45"
first, last = int(sys.argv[1]), int(sys.argv[2])
for suffix in sys.argv[3:]:
    counts = {}
    for shard in range(first, last + 1):
        run = json.load(open(f"{prefix}{suffix}/shard_{shard:02d}_of_64.json"))
        for cell in run["cells"]:
            c = counts.setdefault(cell["distribution"], [0, 0, 0, 0])
            c[0] += cell["failures"]
            c[1] += cell["interruptions_issued"]
            c[2] += cell["interruptions_gentle"]
            c[3] += cell["gentle_ticks_sum"]
    summary = ", ".join(
        f"{d} {c[0]} falls, {100 * c[2] / max(c[1], 1):.1f} % gentle, {c[3] / max(c[2], 1):.0f} ticks each"
        for d, c in counts.items()
    )
    print(f"{suffix or 'no gate'}: {summary}")
