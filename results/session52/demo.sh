#!/usr/bin/env bash
# Session 52: the demo on reading_demo.script with the reading form (the default) and with
# --whole-sentences, no gate; then the transformer's most frequent command in each
# instruction's window after its first 0.5 s (timeline.json).
# Output: results/session52/demo_reading.txt.
set -euo pipefail
cd "$(dirname "$0")/../.."
script=results/session52/reading_demo.script
{
  target/release/examples/demo --script "$script" --no-gate --no-record --out runs/demo_reading52
  target/release/examples/demo --script "$script" --no-gate --no-record --whole-sentences \
    --out runs/demo_whole52
  for run in runs/demo_reading52 runs/demo_whole52; do
    python3 - "$run" <<'PY'
import collections, json, sys
timeline = json.load(open(f"{sys.argv[1]}/timeline.json"))
for k, item in enumerate(timeline["interruptions"]):
    ticks = [t for t in timeline["ticks"] if t["instruction"] == k]
    ticks = ticks[25:]
    counts = collections.Counter(tuple(round(c, 2) for c in t["command"]) for t in ticks)
    command, n = counts.most_common(1)[0]
    print(f"{sys.argv[1]}: '{item['text']}': command (x, y, turn) {command} on {n} of {len(ticks)} ticks")
PY
  done
} 2>&1 | tee results/session52/demo_reading.txt
