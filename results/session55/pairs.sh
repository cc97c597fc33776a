#!/usr/bin/env bash
# Session 55: every sequential composition of two different primitives said canonically
# ("walk forward then stop", 56 lines: results/session55/sequential_pairs.jsonl), closed loop,
# read in the reading form, 8 trials, for each transformer named (NAME=FOLDER), two at a time.
# Why: written53r lost the grammar's own "walk forward then stop" (81 %) while every paraphrase
# set and the ship checks' 100 sampled compositions missed it; this asks whether any other
# canonical pair drifted.
# Usage: results/session55/pairs.sh NAME=FOLDER...   (output results/session55/pairs_NAME.{json,log})
set -euo pipefail
cd "$(dirname "$0")/../.."
run() {
  local name=${1%%=*} folder=${1#*=}
  target/release/examples/eval_generalization --behavior "$folder" \
    --commands results/session55/sequential_pairs.jsonl --trials 8 --read-clauses \
    --json "results/session55/pairs_$name.json" > "results/session55/pairs_$name.log" 2>&1
  echo "$name $(tail -1 "results/session55/pairs_$name.log")"
}
while [ $# -gt 0 ]; do
  run "$1" &
  [ $# -gt 1 ] && run "$2" &
  wait
  shift $(( $# > 1 ? 2 : 1 ))
done
