#!/usr/bin/env bash
# Session 39: the grammar in closed loop (100 sampled instructions per category, 4 trials) and
# the replayed test split of session 38's training run, for one behavior folder.
# Usage: results/session39/grammar.sh NAME FOLDER
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1; folder=$2
for c in composition constrained primitive; do
  target/release/examples/eval_generalization --behavior "$folder" --grammar-sample 100 \
    --grammar-category $c --trials 4 --json results/session39/grammar_${c}_$name.json \
    > results/session39/grammar_${c}_$name.log 2>&1
  tail -2 results/session39/grammar_${c}_$name.log
done
