#!/usr/bin/env bash
# Session 34: the gentle switch (`--gentle-acceleration 0.5`, stored threshold) on the fast_ramp
# stack with the default transformer `ensemble32`, paired with its run without a gate, on grid
# shards 0 and 1; and the floor of every interruption gate on session 33's pairing (ensemble27):
# shards 0-1 with every interruption dropped, beside the gentle switch at threshold 0 (every
# switch gentle). Writes results/session34/gentle_ensemble32_shards01.json and
# results/session34/floor_shards01.json and prints both tables.
set -euo pipefail
cd "$(dirname "$0")/../.."
R=results
shards() { echo "$1/shard_00_of_64.json,$1/shard_01_of_64.json"; }
target/release/examples/eval_interruptions compare \
  --baseline "$(shards $R/full_scale_s34_fast_ramp_ensemble32)" \
  --json $R/session34/gentle_ensemble32_shards01.json \
  "gentle switch:0.089=$(shards $R/full_scale_s34_fast_ramp_ensemble32_gentle05_stored)"
target/release/examples/eval_interruptions compare \
  --baseline "$(shards $R/full_scale_s28_fast_ramp)" \
  --json $R/session34/floor_shards01.json \
  "every interruption dropped=$(shards $R/full_scale_s28_fast_ramp_drop_all)" \
  "gentle switch:0 (every switch)=$(shards $R/full_scale_s33_fast_ramp_gentle05_t0)" \
  "gentle switch:0.089=$(shards $R/full_scale_s33_fast_ramp_gentle05_stored)"
