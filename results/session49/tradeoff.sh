#!/usr/bin/env bash
# Session 49: on grid shards 2-5 of the fast_ramp stack (ensemble45), the gentle switch's
# threshold sweep with the shipped detector (sessions 47-48) and the monitor's point
# (results/session49/monitor_confirm.sh), paired with the runs without a gate, against
# every interruption dropped (`compare --floor`): the falls the interruptions caused, and how
# many of them each gate keeps. Reads results only (a few seconds).
# Usage: results/session49/tradeoff.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
files() { scripts/shard_files.sh "$prefix$1" 2 5; }
target/release/examples/eval_interruptions compare --baseline "$(files "")" \
  --floor "$(files _drop_all)" --json results/session49/tradeoff_shards2to5.json \
  --plot-gentle results/session49/gentle_tradeoff_shards2to5.png \
  "gentle switch:0.089=$(files _gentle05_stored)" \
  "gentle switch:0.02=$(files _gentle05_t0.02)" \
  "gentle switch:0.005=$(files _gentle05_t0.005)" \
  "gentle switch:0=$(files _gentle05_t0)" \
  "gentle switch at 0.005, monitor:0.02=$(files _gentle05_t0.005_monitor002)"
