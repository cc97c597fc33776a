#!/usr/bin/env bash
# Session 54: written53a, written53r's recipe (results/session53/written.sh: written52 and
# written53 taught to ensemble45's encoder in this code's reading form) with every composition
# said canonically anchored at the teacher's code (distill_instructions --canonical-anchors).
# Why: the clause reader sends each composition it reads to the transformer as its canonical
# text, and written53r lets those that are neither sampled nor anchored drift ("walk forward then
# stop": 100 % with written52, 81.1 % with written53r, results/session53/walk_then_stop.jsonl).
# The rule, set before any of its results (the same as written53r's): against written52, both
# read by session 53's reader (written52_r), it goes on to the twelve unseen sets of session 52
# only if dev53 gains more than one standard error per line and dev52 does not lose more than
# one; it may become the default only if the twelve unseen sets then lose no more than one
# standard error per line, and after the checks of a new default (results/session53/ship.sh). If
# written53r is the default by then, written53a replaces it only if, beside that, it does not lose
# more than one standard error per line to written53r on dev53 and gains on the twelve unseen
# sets. The blind test sets (fresh52b, fresh53, fresh53c) are reported whatever the outcome and
# take no part in the rule.
# Usage: results/session54/written_a.sh train|then_stop|rule|unseen|blind
set -euo pipefail
cd "$(dirname "$0")/../.."
folder=runs/written53a_s40
if [ "$1" = train ]; then
  results/session53/written.sh a
  exit
fi
[ -e $folder/behavior.safetensors ] || { echo "train first: $0 train" >&2; exit 1; }
case $1 in
  then_stop)
    target/release/examples/eval_generalization --behavior $folder \
      --commands results/session53/walk_then_stop.jsonl --trials 8 --read-clauses \
      --json results/session54/walk_then_stop_written53a.json \
      > results/session54/walk_then_stop_written53a.log 2>&1
    tail -1 results/session54/walk_then_stop_written53a.log
    exit ;;
  rule) sets=(dev53 dev52) ;;
  unseen) sets=(fresh51 fresh48 fresh45 fresh43 fresh42 fresh41 heldout fresh34 fresh40 fresh46 fresh44 fresh52) ;;
  blind) sets=(fresh52b fresh53 fresh53c) ;;
  *) echo "train, then_stop, rule, unseen or blind" >&2; exit 1 ;;
esac
OUT=results/session54 results/session52/candidate.sh written53a $folder "${sets[@]}"
