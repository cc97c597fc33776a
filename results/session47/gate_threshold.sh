#!/usr/bin/env bash
# Session 47: the gentle switch with the default `ensemble45` on the fast_ramp stack at a lower
# detector threshold, 0.02 (session 33's next point below the stored 0.089), so more risky
# switches are made gently. Chosen on grid shards 0-1 (paired with the runs of
# results/session45/gate_shards01.sh), then confirmed on shards 2-5, which no threshold was chosen
# on: each without a gate, at the stored threshold and at 0.02. Each shard is resumable
# (scripts/full_scale.sh skips finished ones); about 3 min a shard on both cores
# (session 47, alone; sessions 43-45 took 6 to 15 min beside other jobs).
set -euo pipefail
cd "$(dirname "$0")/../.."
behavior=assets/behavior/ensemble45
prefix=results/full_scale_s45_fast_ramp_ensemble45
gentle="--gate detector --detector assets/detector/fast_ramp/adversarial --gentle-acceleration 0.5"
run() { OUT=$1 POLICY=assets/policy/fast_ramp BEHAVIOR=$behavior EXTRA=$2 scripts/full_scale.sh "$3" "$4"; }
run "${prefix}_gentle05_t0.02" "$gentle --threshold 0.02" 0 1
run "$prefix" "" 2 5
run "${prefix}_gentle05_stored" "$gentle" 2 5
run "${prefix}_gentle05_t0.02" "$gentle --threshold 0.02" 2 5
shards() { for i in $(seq "$2" "$3"); do printf "%s/shard_%02d_of_64.json\n" "$1" "$i"; done | paste -sd,; }
compare() {
  target/release/examples/eval_interruptions compare --baseline "$(shards "$prefix" "$1" "$2")" \
    --json "$3" "gentle switch:0.089=$(shards "${prefix}_gentle05_stored" "$1" "$2")" \
    "gentle switch:0.02=$(shards "${prefix}_gentle05_t0.02" "$1" "$2")"
}
compare 0 1 results/session47/gentle_thresholds_shards01.json
compare 2 5 results/session47/gentle_thresholds_shards2to5.json
compare 0 5 results/session47/gentle_thresholds_shards0to5.json
