#!/usr/bin/env bash
# Session 39: the gentle switch (`--gentle-acceleration 0.5`, the detector's stored threshold) on
# the fast_ramp stack with the new default transformer `ensemble39`, paired with its run without
# a gate, grid shards 0-1 (as session 34 did for ensemble32). Runs what is missing (each shard
# resumable), then writes results/session39/gentle_ensemble39_shards01.json and prints the table.
set -euo pipefail
cd "$(dirname "$0")/../.."
R=results
for gate in none gentle; do
  out=$R/full_scale_s39_fast_ramp_ensemble39
  extra=""
  if [ $gate = gentle ]; then
    out=${out}_gentle05_stored
    extra="--gate detector --detector assets/detector/fast_ramp/adversarial --gentle-acceleration 0.5"
  fi
  OUT=$out POLICY=assets/policy/fast_ramp BEHAVIOR=assets/behavior/ensemble39 EXTRA="$extra" \
    scripts/full_scale.sh 0 1
done
shards() { echo "$1/shard_00_of_64.json,$1/shard_01_of_64.json"; }
target/release/examples/eval_interruptions compare \
  --baseline "$(shards $R/full_scale_s39_fast_ramp_ensemble39)" \
  --json $R/session39/gentle_ensemble39_shards01.json \
  "gentle switch:0.089=$(shards $R/full_scale_s39_fast_ramp_ensemble39_gentle05_stored)"
