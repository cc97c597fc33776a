#!/usr/bin/env bash
# Session 44: per-line pairs of a candidate NAME (results/session44/generalization_SET_NAME.json)
# with the default `ensemble42` on each set, on the seven unseen sets together and on all eleven.
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1
unseen="fresh44 fresh43 fresh42 heldout fresh34 fresh40 fresh41"
base() {
  case $1 in
    fresh44) echo results/session44/generalization_fresh44_ensemble42.json ;;
    fresh43) echo results/session43/generalization_fresh43_ensemble42.json ;;
    *) echo "results/session42/generalization_$1_nobroad42_50.json" ;;
  esac
}
pairs() { for set in "$@"; do echo "$(base "$set") results/session44/generalization_${set}_$name.json"; done; }
for set in $unseen dev dev2 dev3 dev4; do
  echo "== $set"; scripts/compare_lines.py $(pairs "$set") --show 4
done
echo "== the seven unseen sets"; scripts/compare_lines.py $(pairs $unseen) --show 0
echo "== all eleven sets"; scripts/compare_lines.py $(pairs $unseen dev dev2 dev3 dev4) --show 0
