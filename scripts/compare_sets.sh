#!/usr/bin/env bash
# Per-line pairs of a candidate with a baseline on paraphrase sets (scripts/compare_lines.py):
# each set, then the unseen sets together, then all of them.
# Usage: scripts/compare_sets.sh CANDIDATE BASELINE "UNSEEN SETS" "OTHER SETS"
#   CANDIDATE and BASELINE are eval_generalization JSON paths with SET in place of the set's
#   name (results/session44/generalization_SET_seeds44_50.json); BASE_<set>=PATH and
#   CAND_<set>=PATH in the environment name the baseline's or the candidate's file of one set
#   instead.
set -euo pipefail
cd "$(dirname "$0")/.."
candidate=$1; baseline=$2; unseen=$3; others=$4
base() { local override="BASE_$1"; echo "${!override:-${baseline//SET/$1}}"; }
cand() { local override="CAND_$1"; echo "${!override:-${candidate//SET/$1}}"; }
pairs() { for set in "$@"; do echo "$(base "$set") $(cand "$set")"; done; }
for set in $unseen $others; do
  echo "== $set"; scripts/compare_lines.py $(pairs "$set") --show 4
done
echo "== the unseen sets ($unseen)"; scripts/compare_lines.py $(pairs $unseen) --show 0
echo "== all the sets"; scripts/compare_lines.py $(pairs $unseen $others) --show 0
