#!/usr/bin/env bash
# Session 46: per-line pairs of a candidate NAME (results/session46/generalization_SET_NAME.json)
# with the default `ensemble45` (session 44's soup, `soup44` in sessions 44-45's files), each
# set, the nine unseen sets together and all thirteen. The rule, set before the candidate's
# results: it ships if the unseen lines are not worse and all thirteen sets gain more than a
# standard error per line. Session 48 added its unseen set fresh48. DIR names the candidate's
# folder (default results/session46; fresh48's file is in results/session48 unless CAND_fresh48
# says otherwise).
set -euo pipefail
cd "$(dirname "$0")/../.."
unseen="fresh48 fresh46 fresh45 fresh44 fresh43 fresh42 heldout fresh34 fresh40 fresh41"
for set in fresh45 dev dev2 dev3 dev4; do
  export "BASE_$set=results/session45/generalization_${set}_soup44.json"
done
export BASE_fresh46=results/session46/generalization_fresh46_ensemble45.json
export BASE_fresh48=results/session48/generalization_fresh48_ensemble45.json
export CAND_fresh48=${CAND_fresh48:-results/session48/generalization_fresh48_$1.json}
scripts/compare_sets.sh "${DIR:-results/session46}/generalization_SET_$1.json" \
  results/session44/generalization_SET_soup44.json "$unseen" "dev dev2 dev3 dev4"
