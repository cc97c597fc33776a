#!/usr/bin/env bash
# Session 42: per-line pairs of a candidate NAME (results/session42/generalization_SET_NAME.json)
# with the default `ensemble39` on each set, on the five unseen sets together and on all nine.
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE_fresh40=results/session40/generalization_fresh40_ensemble39.json \
BASE_fresh41=results/session41/generalization_fresh41_ensemble39.json \
BASE_fresh42=results/session42/generalization_fresh42_ensemble39.json \
  scripts/compare_sets.sh "results/session42/generalization_SET_$1.json" \
  results/session39/generalization_SET_wise65.json \
  "fresh42 heldout fresh34 fresh40 fresh41" "dev dev2 dev3 dev4"
