#!/usr/bin/env bash
# Session 43: per-line pairs of a candidate NAME (results/session43/generalization_SET_NAME.json)
# with the default `ensemble42` on each set, on the six unseen sets together and on all ten.
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1
unseen="fresh43 fresh42 heldout fresh34 fresh40 fresh41"
base() {
  case $1 in
    fresh43) echo results/session43/generalization_fresh43_ensemble42.json ;;
    *) echo "results/session42/generalization_$1_nobroad42_50.json" ;;
  esac
}
pairs() { for set in "$@"; do echo "$(base "$set") results/session43/generalization_${set}_$name.json"; done; }
for set in $unseen dev dev2 dev3 dev4; do
  echo "== $set"; scripts/compare_lines.py $(pairs "$set") --show 4
done
echo "== the six unseen sets"; scripts/compare_lines.py $(pairs $unseen) --show 0
echo "== all ten sets"; scripts/compare_lines.py $(pairs $unseen dev dev2 dev3 dev4) --show 0
