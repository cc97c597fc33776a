#!/usr/bin/env bash
# Session 56: written53ab, written53a's recipe (written52 and written53 taught to ensemble45's
# encoder in session 53's reading form, every composition said canonically anchored at the
# teacher's code) with written53b taught as well: 580 more lines written blind, commands said with
# a reason or in a scene, the kind of line the default reads worst (dev53 87.23 %).
# Why a new rule: the rule of written53r and written53a (lose at most one standard error per line
# on the twelve unseen sets) tightens as two candidates agree on more lines (0.10 points per line
# over 680 lines in session 55). This candidate's rule has fixed margins, and is set here before
# it is trained:
#   step 1 (rule): against written52, both read by session 53's reader (written52_r), dev53 gains
#     more than one standard error per line and dev52 loses at most 0.5 points per line;
#   step 2 (then_stop, unseen): the grammar's "walk forward then stop" and its paraphrases
#     (results/session53/walk_then_stop.jsonl) score at least 99 % overall, and the twelve
#     unseen sets of session 52 lose at most 0.5 points per line against written52;
#   step 3: the checks of a new default (results/session53/ship.sh): the grammar in closed loop at
#     least 99 % in every category, the grammar's 40 parallel commands at least 99 %, grid shard 0
#     with no more falls than written52's, the demo's scenario up.
# It becomes the default only if all three pass. The blind test sets (fresh52b, fresh53,
# fresh53c) are reported whatever the outcome and take no part in the rule.
# Usage: results/session56/written_ab.sh train|then_stop|rule|unseen|blind
set -euo pipefail
cd "$(dirname "$0")/../.."
folder=runs/written53ab_s40
if [ "$1" = train ]; then
  results/session53/written.sh ab
  exit
fi
[ -e $folder/behavior.safetensors ] || { echo "train first: $0 train" >&2; exit 1; }
case $1 in
  then_stop)
    target/release/examples/eval_generalization --behavior $folder \
      --commands results/session53/walk_then_stop.jsonl --trials 8 --read-clauses \
      --json results/session56/walk_then_stop_written53ab.json \
      > results/session56/walk_then_stop_written53ab.log 2>&1
    tail -1 results/session56/walk_then_stop_written53ab.log
    exit ;;
  rule) sets=(dev53 dev52) ;;
  unseen) sets=(fresh51 fresh48 fresh45 fresh43 fresh42 fresh41 heldout fresh34 fresh40 fresh46 fresh44 fresh52) ;;
  blind) sets=(fresh52b fresh53 fresh53c) ;;
  *) echo "train, then_stop, rule, unseen or blind" >&2; exit 1 ;;
esac
OUT=results/session56 results/session52/candidate.sh written53ab $folder "${sets[@]}"
