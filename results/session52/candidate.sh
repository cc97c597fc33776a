#!/usr/bin/env bash
# Session 52: a candidate transformer on paraphrase sets, read in the reading form
# (eval_generalization --read-clauses), 8 trials, in two lanes.
# Usage: [OUT=DIR] [EVAL=BINARY] results/session52/candidate.sh NAME FOLDER SET...
# Output: DIR/generalization_SET_NAME.{json,log} (DIR: results/session52 unless OUT is set).
# SET then_stop (since session 57) is the grammar's "walk forward then stop" and its paraphrases,
# results/session53/walk_then_stop.jsonl.
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1 folder=$2 out=${OUT:-results/session52}
eval=${EVAL:-target/release/examples/eval_generalization}
shift 2
run() {
  for set in "$@"; do
    file=assets/language/paraphrases_$set.jsonl
    [ "$set" = dev ] && file=assets/language/paraphrases.jsonl
    [ "$set" = then_stop ] && file=results/session53/walk_then_stop.jsonl
    "$eval" --behavior "$folder" \
      --commands "$file" --trials 8 --read-clauses \
      --json "$out/generalization_${set}_$name.json" \
      > "$out/generalization_${set}_$name.log" 2>&1
    echo "$set $(tail -1 "$out/generalization_${set}_$name.log")"
  done
}
sets=("$@") lane0=() lane1=()
for i in "${!sets[@]}"; do
  if (( i % 2 == 0 )); then lane0+=("${sets[$i]}"); else lane1+=("${sets[$i]}"); fi
done
run "${lane0[@]}" &
[ ${#lane1[@]} -gt 0 ] && run "${lane1[@]}" &
wait
