#!/usr/bin/env bash
# Session 49: the gate's monitor (`--monitor-threshold M`): after the switch the detector keeps
# judging the running instruction at every tick, and once P(unstable) >= M every later change
# of its commands is gentle (0.5 m/s²) up to the next instruction. On top of the best point so
# far (gentle switch at threshold 0.005, shipped fast_ramp detector), M = 0.5, the stored 0.089
# and 0.02, on grid shards 0-1, paired with the runs without a gate.
# The rule, set before these runs: the M with the fewest random falls on shards 0-1 among those
# with no more adversarial falls than the gate without a monitor (10; ties: the larger M, fewer
# gentle) is run on shards 2-5, where it becomes the recommended point if it keeps fewer random
# falls than 26 and no more adversarial than 10. About 3 min a shard on both cores.
# Usage: results/session49/monitor.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
gate="--gate detector --detector assets/detector/fast_ramp/adversarial --threshold 0.005 --gentle-acceleration 0.5"
series=("no monitor=$(scripts/shard_files.sh "${prefix}_gentle05_t0.005" 0 1)")
for m in 0.5 0.089 0.02; do
  out="${prefix}_gentle05_t0.005_monitor${m/./}"
  scripts/fast_ramp_shards.sh "$out" "$gate --monitor-threshold $m" 0 1
  series+=("monitor $m=$(scripts/shard_files.sh "$out" 0 1)")
done
target/release/examples/eval_interruptions compare \
  --baseline "$(scripts/shard_files.sh "$prefix" 0 1)" \
  --json results/session49/monitor_shards01.json "${series[@]}"
