#!/usr/bin/env bash
# Session 42: the gentle switch on the fast_ramp stack with the new default `ensemble42`, paired
# with its run without a gate, grid shard 0 only (scripts/gentle_gate_pair.sh runs shards 0-1).
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s42_fast_ramp_ensemble42
OUT=$prefix POLICY=assets/policy/fast_ramp BEHAVIOR=assets/behavior/ensemble42 \
  scripts/full_scale.sh 0 0
OUT=${prefix}_gentle05_stored POLICY=assets/policy/fast_ramp BEHAVIOR=assets/behavior/ensemble42 \
  EXTRA="--gate detector --detector assets/detector/fast_ramp/adversarial --gentle-acceleration 0.5" \
  scripts/full_scale.sh 0 0
target/release/examples/eval_interruptions compare --baseline "$prefix/shard_00_of_64.json" \
  --json results/session42/gentle_ensemble42_shard0.json \
  "gentle switch:0.089=${prefix}_gentle05_stored/shard_00_of_64.json"
