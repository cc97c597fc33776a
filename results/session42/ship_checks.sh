#!/usr/bin/env bash
# Session 42: the checks a new default transformer gets, in two lanes on the two cores: the
# grammar in closed loop (100 sampled instructions per category, 4 trials), the grammar's 40
# parallel commands (4 trials), and grid shard 0 with the default policy (to
# results/full_scale_sNN_NAME, sNN from OUT's session folder).
# Usage: [OUT=DIR] results/session42/ship_checks.sh NAME FOLDER (DIR default results/session42)
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1; folder=$2; out=${OUT:-results/session42}
session=$(basename "$out"); session=s${session#session}
OUT=$out scripts/eval_grammar.sh "$name" "$folder" &
(
  target/release/examples/eval_generalization --behavior "$folder" \
    --commands results/session38/parallel_grammar40.jsonl --trials 4 \
    --json "$out/parallel_grammar40_$name.json" \
    > "$out/parallel_grammar40_$name.log" 2>&1
  tail -1 "$out/parallel_grammar40_$name.log"
  POLICY=assets/policy/ppo_finetune_averaged BEHAVIOR="$folder" \
    OUT="results/full_scale_${session}_$name" scripts/full_scale.sh 0 0
) &
wait
