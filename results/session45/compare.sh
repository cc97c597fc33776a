#!/usr/bin/env bash
# Session 45: per-line pairs of a candidate NAME with the default `ensemble42`, each set, the
# unseen sets together and all of them. The candidate's file of a set is
# results/session45/generalization_SET_NAME.json, or session 44's where session 45 has none
# (the undiluted soup's unseen sets ran in session 44). UNSEEN (environment) overrides the
# unseen sets, e.g. without fresh45 for session 44's eleven-set rule.
set -euo pipefail
cd "$(dirname "$0")/../.."
unseen=${UNSEEN:-fresh45 fresh44 fresh43 fresh42 heldout fresh34 fresh40 fresh41}
for set in $unseen dev dev2 dev3 dev4; do
  [ -e "results/session45/generalization_${set}_$1.json" ] ||
    export "CAND_$set=results/session44/generalization_${set}_$1.json"
done
BASE_fresh45=results/session45/generalization_fresh45_ensemble42.json \
BASE_fresh44=results/session44/generalization_fresh44_ensemble42.json \
BASE_fresh43=results/session43/generalization_fresh43_ensemble42.json \
  scripts/compare_sets.sh "results/session45/generalization_SET_$1.json" \
  results/session42/generalization_SET_nobroad42_50.json "$unseen" "dev dev2 dev3 dev4"
