#!/usr/bin/env bash
# Session 43: one behavior folder on all ten paraphrase sets (8 trials each), in two lanes on
# the two cores. Usage: results/session43/eval_all.sh NAME FOLDER
set -euo pipefail
cd "$(dirname "$0")/../.."
export OUT=results/session43
scripts/eval_sets.sh "$1" "$2" fresh43 fresh42 heldout fresh34 dev &
scripts/eval_sets.sh "$1" "$2" fresh40 fresh41 dev2 dev3 dev4 &
wait
