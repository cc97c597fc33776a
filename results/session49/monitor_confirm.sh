#!/usr/bin/env bash
# Session 49: the monitor threshold chosen on shards 0-1 by results/session49/monitor.sh's rule
# (0.02: 4 random / 9 adversarial falls, against 6 / 10 without a monitor) on grid shards 2-5,
# paired with the runs without a gate, beside the same gate without a monitor and every switch
# gentle (session 47); and against every interruption dropped, for the falls no switch causes.
# About 4 min a shard on both cores.
# Usage: results/session49/monitor_confirm.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
gate="--gate detector --detector assets/detector/fast_ramp/adversarial --threshold 0.005 --gentle-acceleration 0.5"
out="${prefix}_gentle05_t0.005_monitor002"
scripts/fast_ramp_shards.sh "$out" "$gate --monitor-threshold 0.02" 2 5
series=("no monitor=$(scripts/shard_files.sh "${prefix}_gentle05_t0.005" 2 5)"
  "monitor 0.02=$(scripts/shard_files.sh "$out" 2 5)"
  "every switch gentle=$(scripts/shard_files.sh "${prefix}_gentle05_t0" 2 5)")
for baseline in "" _drop_all; do
  target/release/examples/eval_interruptions compare \
    --baseline "$(scripts/shard_files.sh "$prefix$baseline" 2 5)" \
    --json "results/session49/monitor_shards2to5${baseline}.json" "${series[@]}"
done
