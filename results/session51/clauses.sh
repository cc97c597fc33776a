#!/usr/bin/env bash
# Session 51: the default transformer (ensemble45) with compositions read clause by clause
# (eval_generalization --read-clauses) on all fifteen paraphrase sets, 8 trials, two lanes.
# Output: results/session51/generalization_SET_clauses51.{json,log}.
set -euo pipefail
cd "$(dirname "$0")/../.."
run() {
  for set in "$@"; do
    file=assets/language/paraphrases_$set.jsonl
    [ "$set" = dev ] && file=assets/language/paraphrases.jsonl
    target/release/examples/eval_generalization --behavior assets/behavior/ensemble45 \
      --commands "$file" --trials 8 --read-clauses \
      --json "results/session51/generalization_${set}_clauses51.json" \
      > "results/session51/generalization_${set}_clauses51.log" 2>&1
    echo "$set $(tail -1 "results/session51/generalization_${set}_clauses51.log")"
  done
}
run fresh51 heldout fresh34 fresh40 fresh41 fresh42 fresh43 fresh44 &
run fresh45 fresh46 fresh48 dev dev2 dev3 dev4 &
wait
