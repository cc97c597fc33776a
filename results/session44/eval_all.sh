#!/usr/bin/env bash
# Session 44: one behavior folder on all eleven paraphrase sets (8 trials each), in two lanes on
# the two cores. Usage: results/session44/eval_all.sh NAME FOLDER
set -euo pipefail
cd "$(dirname "$0")/../.."
export OUT=results/session44
scripts/eval_sets.sh "$1" "$2" fresh44 fresh43 fresh42 heldout fresh34 dev &
scripts/eval_sets.sh "$1" "$2" fresh40 fresh41 dev2 dev3 dev4 &
wait
