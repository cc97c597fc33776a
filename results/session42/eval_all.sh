#!/usr/bin/env bash
# Session 42: one behavior folder on all nine paraphrase sets (8 trials each), in two lanes
# on the two cores. Usage: results/session42/eval_all.sh NAME FOLDER
set -euo pipefail
cd "$(dirname "$0")/../.."
export OUT=results/session42
scripts/eval_sets.sh "$1" "$2" fresh42 heldout fresh34 fresh40 dev &
scripts/eval_sets.sh "$1" "$2" fresh41 dev2 dev3 dev4 &
wait
