#!/usr/bin/env bash
# Session 47: the limits for session 47's gentle switch (results/session47/gate_threshold.sh),
# remeasured with the default `ensemble45` on the shards it was confirmed on (2-5) as session 36
# measured them with `ensemble27` on shards 0-1: every switch gentle (threshold 0) and every
# interruption dropped (the falls the switches do not cause). Then the table of all of them
# against the run without a gate, and the every-switch-gentle run against the drop-all run
# (its new falls are the ones the interruptions cause even when every switch is gentle).
# About 3 min a shard on both cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
scripts/fast_ramp_shards.sh "${prefix}_gentle05_t0" "--gate detector --detector assets/detector/fast_ramp/adversarial --gentle-acceleration 0.5 --threshold 0" 2 5
scripts/fast_ramp_shards.sh "${prefix}_drop_all" "--gate drop-all" 2 5
shards() { scripts/shard_files.sh "$1" 2 5; }
target/release/examples/eval_interruptions compare --baseline "$(shards "$prefix")" \
  --json results/session47/gate_limits_shards2to5.json \
  "gentle switch:0.089=$(shards "${prefix}_gentle05_stored")" \
  "gentle switch:0.02=$(shards "${prefix}_gentle05_t0.02")" \
  "gentle switch:0=$(shards "${prefix}_gentle05_t0")" \
  "every interruption dropped=$(shards "${prefix}_drop_all")"
target/release/examples/eval_interruptions compare --baseline "$(shards "${prefix}_drop_all")" \
  --json results/session47/every_switch_gentle_against_drop_all_shards2to5.json \
  "every switch gentle=$(shards "${prefix}_gentle05_t0")"
