#!/usr/bin/env bash
# Session 48: the fast_ramp detectors retrained on episodes of today's stack (fast_ramp policy,
# default transformer ensemble45), session 28's recipe otherwise (3,000 episodes per
# distribution, learning rate 1e-4, seed 4); the shipped assets/detector/fast_ramp/ came from
# episodes of ensemble27. Every miss of the shipped detector at 0.005 on shards 2-5 is an
# abrupt switch into a running instruction (results/session48/misses.py). Resumable.
set -euo pipefail
cd "$(dirname "$0")/../.."
target/release/examples/train_detector --episodes 3000 --policy assets/policy/fast_ramp \
  --behavior assets/behavior/ensemble45 --learning-rate 1e-4 --out runs/detector48
# Behind the gentle switch (0.5 m/s² both ways) on grid shards 0-1, paired, at its stored
# threshold and at 0.005, against the shipped detector at 0.005. The rule, set before these
# runs: confirmed on shards 2-5 at the threshold of the two with fewer random falls on shards
# 0-1, if it keeps no more random falls (6) and no more adversarial ones (10) than the
# shipped detector there. It kept 10 random falls, so shards 2-5 did not run.
prefix=results/full_scale_s45_fast_ramp_ensemble45
gentle="--gate detector --detector runs/detector48/adversarial --gentle-acceleration 0.5"
scripts/fast_ramp_shards.sh "${prefix}_detector48_gentle05_stored" "$gentle" 0 1
scripts/fast_ramp_shards.sh "${prefix}_detector48_gentle05_t0.005" "$gentle --threshold 0.005" 0 1
# The table, and falls avoided against switches made gently beside session 47's thresholds;
# the same plot on shards 2-5, where every switch gentle (threshold 0) ran.
files() { scripts/shard_files.sh "$prefix$1" "$2" "$3"; }
target/release/examples/eval_interruptions compare --baseline "$(files "" 0 1)" \
  --json results/session48/detector48_shards01.json \
  --plot-gentle results/session48/gentle_tradeoff_shards01.png \
  "shipped detector:0.089=$(files _gentle05_stored 0 1)" \
  "shipped detector:0.02=$(files _gentle05_t0.02 0 1)" \
  "shipped detector:0.005=$(files _gentle05_t0.005 0 1)" \
  "retrained detector:0.117=$(files _detector48_gentle05_stored 0 1)" \
  "retrained detector:0.005=$(files _detector48_gentle05_t0.005 0 1)"
target/release/examples/eval_interruptions compare --baseline "$(files "" 2 5)" \
  --plot-gentle results/session48/gentle_tradeoff_shards2to5.png \
  "shipped detector:0.089=$(files _gentle05_stored 2 5)" \
  "shipped detector:0.02=$(files _gentle05_t0.02 2 5)" \
  "shipped detector:0.005=$(files _gentle05_t0.005 2 5)" \
  "shipped detector:0=$(files _gentle05_t0 2 5)"
