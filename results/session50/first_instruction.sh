#!/usr/bin/env bash
# Session 50: the monitor also watching each episode's first instruction
# (`--monitor-first-instruction`), at session 49's recommended point (gentle switch at 0.005,
# gentle 0.5, monitor 0.02), on grid shards 2-7 of the fast_ramp stack (ensemble45), paired with
# the runs without a gate and with every interruption dropped (the falls the first instruction
# causes alone, which session 49's monitor cannot reach: 12 of the 14 random falls it kept on
# shards 2-5). Rule, set before the run: recommend the flag if over shards 2-7 it has no more
# falls than the monitor alone for either distribution (20 random, 15 adversarial), at least 90 %
# fewer random falls than the ungated run, and 0 % ignored. About 4 min a shard on both cores.
# Usage: results/session50/first_instruction.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=results/full_scale_s45_fast_ramp_ensemble45
gate="--gate detector --detector assets/detector/fast_ramp/adversarial --threshold 0.005 --gentle-acceleration 0.5 --monitor-threshold 0.02"
out="${prefix}_gentle05_t0.005_monitor002_first"
scripts/fast_ramp_shards.sh "$out" "$gate --monitor-first-instruction" 2 7
files() { scripts/shard_files.sh "$prefix$1" 2 7; }
target/release/examples/eval_interruptions compare --baseline "$(files "")" \
  --floor "$(files _drop_all)" --json results/session50/first_instruction_shards2to7.json \
  "gentle switch at 0.005=$(files _gentle05_t0.005)" \
  "monitor 0.02=$(files _gentle05_t0.005_monitor002)" \
  "monitor 0.02, first instructions too=$(files _gentle05_t0.005_monitor002_first)" \
  | tee results/session50/first_instruction_shards2to7.txt
