#!/usr/bin/env bash
# Session 42: the checks a new default transformer gets, in two lanes on the two cores: the
# grammar in closed loop (100 sampled instructions per category, 4 trials), the grammar's 40
# parallel commands (4 trials), and grid shard 0 with the default policy.
# Usage: results/session42/ship_checks.sh NAME FOLDER
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1; folder=$2
OUT=results/session42 scripts/eval_grammar.sh "$name" "$folder" &
(
  target/release/examples/eval_generalization --behavior "$folder" \
    --commands results/session38/parallel_grammar40.jsonl --trials 4 \
    --json "results/session42/parallel_grammar40_$name.json" \
    > "results/session42/parallel_grammar40_$name.log" 2>&1
  tail -1 "results/session42/parallel_grammar40_$name.log"
  POLICY=assets/policy/ppo_finetune_averaged BEHAVIOR="$folder" \
    OUT="results/full_scale_s42_$name" scripts/full_scale.sh 0 0
) &
wait
