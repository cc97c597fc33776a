#!/usr/bin/env bash
# Session 48: the gentle switch's bound itself, never swept since session 33 chose 0.5 m/s²:
# 0.25 and 1 (both ways) at threshold 0.005 with the shipped detector, on grid shards 0-1,
# paired with the runs of results/session47/gate_threshold.sh. The rule, set before these
# runs: a bound is confirmed on shards 2-5 if on shards 0-1 it keeps fewer random falls than
# 0.5 (6) and no more adversarial ones (10). About 3 min a shard on both cores.
# Usage: results/session48/gentle_acceleration.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
gate="--gate detector --detector assets/detector/fast_ramp/adversarial --threshold 0.005"
series=("0.5 m/s²=$(scripts/shard_files.sh "${prefix}_gentle05_t0.005" 0 1)")
for a in 0.25 1; do
  out="${prefix}_gentle${a/./}_t0.005"
  scripts/fast_ramp_shards.sh "$out" "$gate --gentle-acceleration $a" 0 1
  series+=("$a m/s²=$(scripts/shard_files.sh "$out" 0 1)")
done
target/release/examples/eval_interruptions compare \
  --baseline "$(scripts/shard_files.sh "$prefix" 0 1)" \
  --json results/session48/gentle_acceleration_shards01.json "${series[@]}"
