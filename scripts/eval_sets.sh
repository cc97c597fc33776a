#!/usr/bin/env bash
# eval_generalization of one behavior folder on paraphrase sets (8 trials each), a JSON and a
# log per set in $OUT (default results/).
# Usage: OUT=DIR scripts/eval_sets.sh NAME FOLDER SET... (SET: dev dev2 dev3 dev4 heldout fresh34 fresh40 fresh41)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${OUT:-results}
name=$1; folder=$2; shift 2
for set in "$@"; do
  file=assets/language/paraphrases_$set.jsonl
  [ "$set" = dev ] && file=assets/language/paraphrases.jsonl
  target/release/examples/eval_generalization --behavior "$folder" --commands "$file" --trials 8 \
    --json "$out/generalization_${set}_$name.json" > "$out/generalization_${set}_$name.log" 2>&1
  tail -2 "$out/generalization_${set}_$name.log"
done
