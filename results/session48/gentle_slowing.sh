#!/usr/bin/env bash
# Session 48: gentle switches whose bounds differ for slowing down and speeding up, against
# session 47's symmetric one (0.5 m/s² both ways), at session 47's best threshold, 0.005,
# paired with the same episodes as results/session47/gate_threshold.sh.
# 1. Speeding up only ramped ("ramp speeding up only" in the tables; `--gentle-acceleration 0.5
#    --gentle-deceleration inf`: a command component shrinking towards zero follows the
#    transformer at once, at the fast_ramp policy's own 3 m/s²). Why: of the 12 random falls
#    on shards 2-5 left when every switch is gentle, 4 did not fall without a gate (the robot
#    was running, and an abrupt switch to a slower command had saved it). Planned on all six
#    shards; stopped after shards 0-3, worse on each pair.
# 2. Slowing down only ramped ("ramp slowing down only"; `--gentle-acceleration 3
#    --gentle-deceleration 0.5`: speeding up as fast as the policy's own ramp), to cut the lag
#    a gentle switch costs. The rule, set before its results: confirmed on shards 2-5 if on
#    shards 0-1 it keeps no more than 2 falls more than the symmetric switch on either
#    distribution. It kept 22 and 24 more, so it ran on shards 0-1 only.
# About 3 min a shard on both cores.
# Usage: results/session48/gentle_slowing.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
gate="--gate detector --detector assets/detector/fast_ramp/adversarial --threshold 0.005"
scripts/fast_ramp_shards.sh "${prefix}_gentle05_speedup_t0.005" "$gate --gentle-acceleration 0.5 --gentle-deceleration inf" 0 3
scripts/fast_ramp_shards.sh "${prefix}_gentle05_slowdown_t0.005" "$gate --gentle-acceleration 3 --gentle-deceleration 0.5" 0 1
compare() {
  target/release/examples/eval_interruptions compare \
    --baseline "$(scripts/shard_files.sh "$prefix" "$1" "$2")" --json "$3" \
    "symmetric=$(scripts/shard_files.sh "${prefix}_gentle05_t0.005" "$1" "$2")" "${@:4}"
}
speedup() { echo "ramp speeding up only=$(scripts/shard_files.sh "${prefix}_gentle05_speedup_t0.005" "$1" "$2")"; }
slowdown() { echo "ramp slowing down only=$(scripts/shard_files.sh "${prefix}_gentle05_slowdown_t0.005" "$1" "$2")"; }
compare 0 1 results/session48/gentle_bounds_shards01.json "$(speedup 0 1)" "$(slowdown 0 1)"
compare 2 3 results/session48/gentle_bounds_shards23.json "$(speedup 2 3)"
