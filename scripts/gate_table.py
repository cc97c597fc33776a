#!/usr/bin/env python3
"""Paired gate figures from `eval_interruptions --json` results on the same episodes.

Usage: scripts/gate_table.py BASELINE.json[,SHARD2.json...] [NAME=GATED.json[,...] ...]

BASELINE is the run without a gate; each NAME=GATED is a run on the same grid, seed and shard
(so episode for episode the same starts, instructions and interruption times) with a gate or
with `--gate drop-all`. Comma-separated files are summed (shards of one run). Prints per
distribution: falls of all episodes, the failure reduction against the baseline, interruptions
ignored (%) and mean command delay (ticks per interruption issued), as the paper reports them.
"""
import json
import sys


def load(paths):
    totals = {}
    config = None
    for path in paths.split(","):
        run = json.load(open(path))
        key = {k: v for k, v in run["config"].items() if k != "shard"}, run["config"]["shard"]
        if config is not None and config[0] != key[0]:
            raise SystemExit(f"{path}: another grid configuration than the other files")
        config = key
        for cell in run["cells"]:
            t = totals.setdefault(cell["distribution"], [0, 0, 0, 0, 0])
            t[0] += cell["episodes"]
            t[1] += cell["failures"]
            t[2] += cell["interruptions_issued"]
            t[3] += cell["interruptions_ignored"]
            t[4] += cell["delay_ticks_sum"]
    return totals, config


if len(sys.argv) < 2:
    raise SystemExit(__doc__)
baseline, base_config = load(sys.argv[1])
print("| run | distribution | episodes | falls | reduction | ignored | mean delay (ticks) |")
print("|---|---|---|---|---|---|---|")
for distribution, (episodes, falls, _, _, _) in baseline.items():
    print(f"| no gate | {distribution} | {episodes} | {falls} ({100 * falls / episodes:.2f} %) | | | |")
for arg in sys.argv[2:]:
    name, _, paths = arg.partition("=")
    gated, config = load(paths)
    if config != base_config:
        raise SystemExit(f"{name}: not the baseline's episodes (grid, seed or shards differ)")
    for distribution, (episodes, falls, issued, ignored, delay) in gated.items():
        base_falls = baseline[distribution][1]
        reduction = f"{100 * (base_falls - falls) / base_falls:.1f} %" if base_falls else "n/a"
        print(
            f"| {name} | {distribution} | {episodes} | {falls} ({100 * falls / episodes:.2f} %)"
            f" | {reduction} | {100 * ignored / max(issued, 1):.2f} %"
            f" | {delay / max(issued, 1):.2f} |"
        )
