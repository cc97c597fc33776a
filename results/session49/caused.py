#!/usr/bin/env python3
"""Falls the interruptions cause, and how many of them each gated run keeps: an episode's fall
is caused by its interruptions when the same episode does not fall with every interruption
dropped (`--gate drop-all`). Paired episode by episode on grid shards FIRST..LAST.

Usage: results/session49/caused.py FIRST LAST SUFFIX...   (run folders
results/full_scale_s45_fast_ramp_ensemble45SUFFIX)
"""
import json
import sys

prefix = "results/full_scale_s45_fast_ramp_ensemble45"
first, last = int(sys.argv[1]), int(sys.argv[2])


def falls(suffix):
    out = set()
    for shard in range(first, last + 1):
        for fall in json.load(open(f"{prefix}{suffix}/shard_{shard:02d}_of_64.json"))["falls"]:
            c = fall["cell"]
            out.add((c["distribution"], shard, c["frequency"], c["interruptions"], fall["index"]))
    return out


floor, ungated = falls("_drop_all"), falls("")
report = {}
for distribution in ("random", "adversarial"):
    caused = {k for k in ungated - floor if k[0] == distribution}
    row = {"ungated_falls": sum(k[0] == distribution for k in ungated),
           "falls_with_every_interruption_dropped": sum(k[0] == distribution for k in floor),
           "caused_by_interruptions": len(caused), "runs": {}}
    for suffix in sys.argv[3:]:
        run = {k for k in falls(suffix) if k[0] == distribution}
        kept = run - floor
        row["runs"][suffix] = {"falls": len(run), "caused_kept": len(kept),
                               "caused_avoided_pct": 100 * (1 - len(kept) / max(len(caused), 1))}
    report[distribution] = row
print(json.dumps(report, indent=1))
