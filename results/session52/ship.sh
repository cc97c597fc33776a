#!/usr/bin/env bash
# Session 52: the written paraphrases' student (runs/written52_s40) as assets/behavior/written52,
# and the checks a new default transformer gets (session 45's): session 42's ship checks (the
# grammar in closed loop, 100 sampled instructions per category, 4 trials; the grammar's 40
# parallel commands; grid shard 0 with the default policy), the demo's scenario, and grid shard
# 0 of the fast_ramp stack without and with the gentle switch, paired.
set -euo pipefail
cd "$(dirname "$0")/../.."
folder=assets/behavior/written52
mkdir -p $folder
cp runs/written52_s40/behavior.json runs/written52_s40/behavior.safetensors $folder/
OUT=results/session52 results/session42/ship_checks.sh written52 $folder
target/release/examples/demo --no-record --behavior $folder > results/session52/demo_written52.txt 2>&1
tail -3 results/session52/demo_written52.txt
LAST=0 scripts/gentle_gate_pair.sh $folder results/full_scale_s52_fast_ramp_written52 \
  results/session52/gentle_written52_shard0.json
