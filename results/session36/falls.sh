#!/usr/bin/env bash
# Session 36: which episodes fall on the fast_ramp stack (ensemble27, as sessions 28 and 33) with
# every interruption dropped and with every switch gentle (threshold 0), grid shards 0-1, now
# that every run records its falls; the compare lists the falls of the gentle run whose episode
# stayed up with every interruption dropped (the falls the interruptions caused).
# The runs: for D in drop_all gentle05_t0:
#   POLICY=assets/policy/fast_ramp BEHAVIOR=assets/behavior/ensemble27 \
#   OUT=results/full_scale_s36_fast_ramp_$D EXTRA="--gate drop-all" scripts/full_scale.sh 0 1
#   (gentle05_t0: EXTRA="--gate detector --detector assets/detector/fast_ramp/adversarial
#    --threshold 0 --gentle-acceleration 0.5")
set -euo pipefail
cd "$(dirname "$0")/../.."
R=results
shards() { echo "$1/shard_00_of_64.json,$1/shard_01_of_64.json"; }
target/release/examples/eval_interruptions compare \
  --baseline "$(shards $R/full_scale_s36_fast_ramp_drop_all)" \
  --json $R/session36/falls_every_switch_gentle_against_drop_all.json \
  "every switch gentle=$(shards $R/full_scale_s36_fast_ramp_gentle05_t0)"
