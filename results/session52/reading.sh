#!/usr/bin/env bash
# Session 52: the default transformer (ensemble45) with every command read as the stack reads it
# (eval_generalization --read-clauses: the reading form of ilc_behavior::lexicon, tidy and in
# taught words, and compositions clause by clause), 8 trials, on every paraphrase set, in two
# lanes. Output: results/session52/generalization_SET_reading52.{json,log}.
# Usage: results/session52/reading.sh [SET...]   (default: all seventeen sets)
set -euo pipefail
cd "$(dirname "$0")/../.."
run() {
  for set in "$@"; do
    file=assets/language/paraphrases_$set.jsonl
    [ "$set" = dev ] && file=assets/language/paraphrases.jsonl
    target/release/examples/eval_generalization --behavior assets/behavior/ensemble45 \
      --commands "$file" --trials 8 --read-clauses \
      --json "results/session52/generalization_${set}_reading52.json" \
      > "results/session52/generalization_${set}_reading52.log" 2>&1
    echo "$set $(tail -1 "results/session52/generalization_${set}_reading52.log")"
  done
}
sets=("$@")
[ ${#sets[@]} -gt 0 ] || sets=(fresh52 dev52 fresh51 heldout fresh34 fresh40 fresh41 fresh42 fresh43 fresh44 fresh45 fresh46 fresh48 dev dev2 dev3 dev4)
lane0=() lane1=()
for i in "${!sets[@]}"; do
  if (( i % 2 == 0 )); then lane0+=("${sets[$i]}"); else lane1+=("${sets[$i]}"); fi
done
run "${lane0[@]}" &
[ ${#lane1[@]} -gt 0 ] && run "${lane1[@]}" &
wait
