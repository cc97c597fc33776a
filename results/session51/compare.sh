#!/usr/bin/env bash
# Session 51: per-line pairs of the default transformer with compositions read clause by clause
# (results/session51/generalization_SET_clauses51.json, from clauses.sh) against the default
# reading whole sentences (the same ensemble45 weights; session 44-48's files, and this
# session's baseline.sh for fresh51), each set, the eleven unseen sets together and all fifteen.
# Then the per-category figures of both (results/session42/summary.py).
set -euo pipefail
cd "$(dirname "$0")/../.."
name=${1:-clauses51}
unseen="fresh51 fresh48 fresh46 fresh45 fresh44 fresh43 fresh42 heldout fresh34 fresh40 fresh41"
for set in fresh45 dev dev2 dev3 dev4; do
  export "BASE_$set=results/session45/generalization_${set}_soup44.json"
done
export BASE_fresh46=results/session46/generalization_fresh46_ensemble45.json
export BASE_fresh48=results/session48/generalization_fresh48_ensemble45.json
export BASE_fresh51=results/session51/generalization_fresh51_ensemble45.json
scripts/compare_sets.sh "results/session51/generalization_SET_$name.json" \
  results/session44/generalization_SET_soup44.json "$unseen" "dev dev2 dev3 dev4"
base() { local override="BASE_$1"; echo "${!override:-results/session44/generalization_$1_soup44.json}"; }
echo "== whole sentences (ensemble45)"
python3 results/session42/summary.py $(for s in $unseen dev dev2 dev3 dev4; do base "$s"; done) | tail -2
echo "== $name"
python3 results/session42/summary.py $(for s in $unseen dev dev2 dev3 dev4; do echo "results/session51/generalization_${s}_$name.json"; done) | tail -2
