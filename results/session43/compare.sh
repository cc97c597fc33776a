#!/usr/bin/env bash
# Session 43: per-line pairs of a candidate NAME (results/session43/generalization_SET_NAME.json)
# with the default `ensemble42` on each set, on the six unseen sets together and on all ten.
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE_fresh43=results/session43/generalization_fresh43_ensemble42.json \
  scripts/compare_sets.sh "results/session43/generalization_SET_$1.json" \
  results/session42/generalization_SET_nobroad42_50.json \
  "fresh43 fresh42 heldout fresh34 fresh40 fresh41" "dev dev2 dev3 dev4"
