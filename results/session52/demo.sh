#!/usr/bin/env bash
# Session 52: the demo on reading_demo.script with the reading form (the default) and with
# --whole-sentences, no gate; then the transformer's two most frequent commands in each
# instruction's window after its first 0.5 s (timeline.json).
# Output: results/session52/demo_reading.txt.
# Usage: results/session52/demo.sh [SCRIPT OUTPUT TAG] (session 53: reading_demo53.script,
# results/session53/demo_reading.txt, 53)
set -euo pipefail
cd "$(dirname "$0")/../.."
script=${1:-results/session52/reading_demo.script}
output=${2:-results/session52/demo_reading.txt}
tag=${3:-52}
{
  target/release/examples/demo --script "$script" --no-gate --no-record --out "runs/demo_reading$tag"
  target/release/examples/demo --script "$script" --no-gate --no-record --whole-sentences \
    --out "runs/demo_whole$tag"
  for run in "runs/demo_reading$tag" "runs/demo_whole$tag"; do
    python3 - "$run" <<'PY'
import collections, json, sys
timeline = json.load(open(f"{sys.argv[1]}/timeline.json"))
for k, item in enumerate(timeline["interruptions"]):
    ticks = [t for t in timeline["ticks"] if t["instruction"] == k]
    ticks = ticks[25:]
    counts = collections.Counter(tuple(round(c, 2) for c in t["command"]) for t in ticks)
    if not counts:
        print(f"{sys.argv[1]}: '{item['text']}': not executed")
        continue
    sent = "; ".join(f"{command} on {n}" for command, n in counts.most_common(2))
    print(f"{sys.argv[1]}: '{item['text']}': command (x, y, turn) {sent} of {len(ticks)} ticks")
PY
  done
} 2>&1 | tee "$output"
