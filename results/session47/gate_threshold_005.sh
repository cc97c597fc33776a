#!/usr/bin/env bash
# Session 47, after results/session47/gate_threshold.sh and gate_limits.sh: one point further
# down, threshold 0.005, on grid shards 0-1 (choice) and 2-5 (confirmation), paired with the
# same runs without a gate; about 3 min a shard on both cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
OUT=${prefix}_gentle05_t0.005 POLICY=assets/policy/fast_ramp BEHAVIOR=assets/behavior/ensemble45 \
  EXTRA="--gate detector --detector assets/detector/fast_ramp/adversarial --gentle-acceleration 0.5 --threshold 0.005" \
  scripts/full_scale.sh 0 5
shards() { for i in $(seq "$2" "$3"); do printf "%s/shard_%02d_of_64.json\n" "$1" "$i"; done | paste -sd,; }
for range in "0 1 01" "2 5 2to5"; do
  set -- $range
  target/release/examples/eval_interruptions compare --baseline "$(shards "$prefix" "$1" "$2")" \
    --json "results/session47/gentle_threshold_0.005_shards$3.json" \
    "gentle switch:0.02=$(shards "${prefix}_gentle05_t0.02" "$1" "$2")" \
    "gentle switch:0.005=$(shards "${prefix}_gentle05_t0.005" "$1" "$2")"
done
