#!/usr/bin/env bash
# Session 47: the gentle switch with the default `ensemble45` on the fast_ramp stack at lower
# detector thresholds than the stored 0.089, so more risky switches are made gently: 0.02
# (session 33's next sweep point), then 0.005 (run after 0.02 and the limits of
# results/session47/gate_limits.sh). Each was chosen on grid shards 0-1 (paired with the runs of
# results/session45/gate_shards01.sh) and confirmed on shards 2-5, which no threshold was chosen
# on: there each shard ran without a gate, at the stored threshold and at each lower one. Each
# shard is resumable (scripts/full_scale.sh skips finished ones); about 3 min a shard on both
# cores (session 47, alone; sessions 43-45 took 6 to 15 min beside other jobs).
# Usage: results/session47/gate_threshold.sh [THRESHOLD...]   (default 0.02 0.005)
set -euo pipefail
cd "$(dirname "$0")/../.."
thresholds=("$@")
[ ${#thresholds[@]} -gt 0 ] || thresholds=(0.02 0.005)
prefix=results/full_scale_s45_fast_ramp_ensemble45
gentle="--gate detector --detector assets/detector/fast_ramp/adversarial --gentle-acceleration 0.5"
scripts/fast_ramp_shards.sh "$prefix" "" 2 5
scripts/fast_ramp_shards.sh "${prefix}_gentle05_stored" "$gentle" 2 5
for t in "${thresholds[@]}"; do scripts/fast_ramp_shards.sh "${prefix}_gentle05_t$t" "$gentle --threshold $t" 0 5; done
compare() {
  local series=("gentle switch:0.089=$(scripts/shard_files.sh "${prefix}_gentle05_stored" "$1" "$2")")
  for t in "${thresholds[@]}"; do
    series+=("gentle switch:$t=$(scripts/shard_files.sh "${prefix}_gentle05_t$t" "$1" "$2")")
  done
  target/release/examples/eval_interruptions compare \
    --baseline "$(scripts/shard_files.sh "$prefix" "$1" "$2")" --json "$3" "${series[@]}"
}
compare 0 1 results/session47/gentle_thresholds_shards01.json
compare 2 5 results/session47/gentle_thresholds_shards2to5.json
compare 0 5 results/session47/gentle_thresholds_shards0to5.json
