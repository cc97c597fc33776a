#!/usr/bin/env bash
# Session 50: the monitor watching first instructions too on grid shards 0-1 (where session 49
# chose M = 0.02), so that all eight shards 0-7 have the run; with this binary the results also
# record how long the first instructions' commands were held short (first_gentle_ticks).
# About 4 min a shard on both cores.
# Usage: results/session50/first_instruction_shards01.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
gate="--gate detector --detector assets/detector/fast_ramp/adversarial --threshold 0.005 --gentle-acceleration 0.5 --monitor-threshold 0.02"
scripts/fast_ramp_shards.sh "${prefix}_gentle05_t0.005_monitor002_first" "$gate --monitor-first-instruction" 0 1
files() { scripts/shard_files.sh "$prefix$1" 0 1; }
target/release/examples/eval_interruptions compare --baseline "$(files "")" \
  --json results/session50/first_instruction_shards01.json \
  "monitor 0.02=$(files _gentle05_t0.005_monitor002)" \
  "monitor 0.02, first instructions too=$(files _gentle05_t0.005_monitor002_first)" \
  | tee results/session50/first_instruction_shards01.txt
