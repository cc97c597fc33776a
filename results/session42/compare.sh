#!/usr/bin/env bash
# Session 42: per-line pairs of a candidate NAME (results/session42/generalization_SET_NAME.json)
# with the default `ensemble39` on each set, on the five unseen sets together and on all nine.
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1
base() {
  case $1 in
    fresh40) echo results/session40/generalization_fresh40_ensemble39.json ;;
    fresh41) echo results/session41/generalization_fresh41_ensemble39.json ;;
    fresh42) echo results/session42/generalization_fresh42_ensemble39.json ;;
    *) echo "results/session39/generalization_$1_wise65.json" ;;
  esac
}
pairs() { for set in "$@"; do echo "$(base "$set") results/session42/generalization_${set}_$name.json"; done; }
for set in fresh42 heldout fresh34 fresh40 fresh41 dev dev2 dev3 dev4; do
  echo "== $set"; scripts/compare_lines.py $(pairs "$set") --show 4
done
echo "== the five unseen sets"; scripts/compare_lines.py $(pairs fresh42 heldout fresh34 fresh40 fresh41) --show 0
echo "== all nine sets"; scripts/compare_lines.py $(pairs fresh42 heldout fresh34 fresh40 fresh41 dev dev2 dev3 dev4) --show 0
