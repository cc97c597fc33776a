#!/usr/bin/env bash
# The grammar in closed loop: 100 sampled instructions per category, 4 trials, for one behavior
# folder; a JSON and a log per category in $OUT (default results/).
# Usage: OUT=DIR scripts/eval_grammar.sh NAME FOLDER
set -euo pipefail
cd "$(dirname "$0")/.."
out=${OUT:-results}
name=$1; folder=$2
for c in composition constrained primitive; do
  target/release/examples/eval_generalization --behavior "$folder" --grammar-sample 100 \
    --grammar-category $c --trials 4 --json "$out/grammar_${c}_$name.json" \
    > "$out/grammar_${c}_$name.log" 2>&1
  tail -2 "$out/grammar_${c}_$name.log"
done
