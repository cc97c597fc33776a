#!/usr/bin/env bash
# Session 57: written57, written53ab's recipe (written52, written53 and written53b taught to
# ensemble45's encoder in the reading form, every composition said canonically anchored at the
# teacher's code, seed 40) with written57 taught as well: 800 more lines written blind by two
# helpers (results/session57/prompts.md, prompts C and D): single and timed moves said with how
# they are to be done or what not to do ("on the spot", "keep facing me", "without turning"),
# and two-move commands in context. Prompts C and D were written after reading fresh53c's worst
# lines, so fresh53c is not blind for this candidate; fresh57 is.
# The rule, set here before it is trained (fixed margins, as session 56's):
#   step 1 (rule): against written53ab (the default), both read by the same reader (this
#     session's if results/session57/reader.sh ships it, else session 56's), dev57 gains more
#     than one standard error per line, and dev53 and dev52 together lose at most 0.5 points per
#     line;
#   step 2 (then_stop, unseen): "walk forward then stop" and its paraphrases
#     (results/session53/walk_then_stop.jsonl) at least 99 % overall, and the twelve unseen sets
#     of session 52 lose at most 0.5 points per line against written53ab;
#   step 3: the checks of a new default (results/session53/ship.sh written57): the grammar in
#     closed loop at least 99 % in every category, the 40 parallel commands at least 99 %, grid
#     shard 0 with no more falls than written53ab's, the demo's scenario up.
# It becomes the default only if all three pass. fresh57 (blind), fresh52b, fresh53 and fresh53c
# are reported whatever the outcome and take no part in the rule.
# Usage: results/session57/written57.sh train|then_stop|rule|unseen|blind
# (session 58's results/session58/written58.sh runs this script with SESSION=58 and its own
# RULE_SETS and BLIND_SETS: the same dispatch for written58)
set -euo pipefail
cd "$(dirname "$0")/../.."
session=${SESSION:-57}
name=written$session folder=runs/written${session}_s40
if [ "$1" = train ]; then
  results/session53/written.sh "$session"
  exit
fi
[ "$(tail -n +2 $folder/distillation.csv 2>/dev/null | wc -l)" -ge 5 ] ||
  { echo "training has not finished: $0 train" >&2; exit 1; }
case $1 in
  then_stop) sets=(then_stop) ;;
  rule) read -ra sets <<< "${RULE_SETS:-dev57 dev53 dev52}" ;;
  unseen) sets=(fresh51 fresh48 fresh45 fresh43 fresh42 fresh41 heldout fresh34 fresh40 fresh46 fresh44 fresh52) ;;
  blind) read -ra sets <<< "${BLIND_SETS:-fresh57 fresh52b fresh53 fresh53c}" ;;
  *) echo "train, then_stop, rule, unseen or blind" >&2; exit 1 ;;
esac
OUT=results/session$session results/session52/candidate.sh $name $folder "${sets[@]}"
