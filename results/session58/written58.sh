#!/usr/bin/env bash
# Session 58: written58, written57's recipe (written52, written53, written53b and written57 taught
# to ensemble45's encoder in the reading form, every composition said canonically anchored at
# the teacher's code, seed 40) with written58 taught as well: 799 more lines written blind by
# three helpers (results/session58/prompts.md, prompts Ga, Gb and H): timed or counted moves in
# context, and two-move commands where one or both moves are timed or counted, after the test
# sets showed constrained commands in context reading worst. The prompts were written before
# dev58 or fresh58 was read by any model; no helper saw a set.
# The rule, set here before it is trained (fixed margins, as session 57's):
#   step 1 (rule): against written57 (the default), both read by the same reader (this
#     session's if results/session58/reader.sh ships it, else session 57's), dev58 gains more
#     than one standard error per line, and dev57, dev53 and dev52 together lose at most 0.5
#     points per line;
#   step 2 (then_stop, unseen): "walk forward then stop" and its paraphrases
#     (results/session53/walk_then_stop.jsonl) at least 99 % overall, and the twelve unseen sets
#     of session 52 lose at most 0.5 points per line against written57;
#   step 3: the checks of a new default (OUT=results/session58 results/session53/ship.sh
#     written58): the grammar in closed loop at least 99 % in every category, the 40 parallel
#     commands at least 99 %, grid shard 0 with no more falls than written57's, the demo's
#     scenario up.
# It becomes the default only if all three pass. fresh58 (blind), fresh57, fresh52b, fresh53 and
# fresh53c are reported whatever the outcome and take no part in the rule.
# Usage: results/session58/written58.sh train|then_stop|rule|unseen|blind
# (session 57's dispatch, results/session57/written57.sh, with this session's sets)
set -euo pipefail
cd "$(dirname "$0")/../.."
SESSION=58 RULE_SETS="dev58 dev57 dev53 dev52" BLIND_SETS="fresh58 fresh57 fresh52b fresh53 fresh53c" \
  exec results/session57/written57.sh "$@"
