#!/usr/bin/env bash
# Session 39: eval_generalization of one behavior folder on paraphrase sets.
# Usage: results/session39/eval_sets.sh NAME FOLDER SET... (SET: dev dev2 dev3 dev4 heldout fresh34)
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1; folder=$2; shift 2
for set in "$@"; do
  file=assets/language/paraphrases_$set.jsonl
  [ "$set" = dev ] && file=assets/language/paraphrases.jsonl
  target/release/examples/eval_generalization --behavior "$folder" --commands "$file" --trials 8 \
    --json results/session39/generalization_${set}_$name.json > results/session39/generalization_${set}_$name.log 2>&1
  tail -2 results/session39/generalization_${set}_$name.log
done
