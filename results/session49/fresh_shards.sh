#!/usr/bin/env bash
# Session 49: grid shards 6-7 of the fast_ramp stack (ensemble45), never run before on it, as a
# third confirmation of the monitor (results/session49/monitor.sh chose 0.02 on shards 0-1,
# monitor_confirm.sh confirmed it on 2-5): without a gate, with every interruption dropped, the
# gentle switch at 0.005 without and with the monitor at 0.02; then the pairs, with the falls
# the interruptions caused (`compare --floor`). About 3.5 min a shard on both cores.
# Usage: results/session49/fresh_shards.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
gate="--gate detector --detector assets/detector/fast_ramp/adversarial --threshold 0.005 --gentle-acceleration 0.5"
scripts/fast_ramp_shards.sh "$prefix" "" 6 7
scripts/fast_ramp_shards.sh "${prefix}_gentle05_t0.005_monitor002" "$gate --monitor-threshold 0.02" 6 7
scripts/fast_ramp_shards.sh "${prefix}_gentle05_t0.005" "$gate" 6 7
scripts/fast_ramp_shards.sh "${prefix}_drop_all" "--gate drop-all" 6 7
files() { scripts/shard_files.sh "$prefix$1" 6 7; }
target/release/examples/eval_interruptions compare --baseline "$(files "")" \
  --floor "$(files _drop_all)" --json results/session49/monitor_shards67.json \
  "gentle switch at 0.005=$(files _gentle05_t0.005)" \
  "gentle switch at 0.005, monitor 0.02=$(files _gentle05_t0.005_monitor002)"
