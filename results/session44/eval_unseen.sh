#!/usr/bin/env bash
# Session 44: one behavior folder on the seven unseen paraphrase sets only (8 trials each), in
# two lanes. Usage: results/session44/eval_unseen.sh NAME FOLDER
set -euo pipefail
cd "$(dirname "$0")/../.."
export OUT=results/session44
scripts/eval_sets.sh "$1" "$2" fresh44 fresh43 heldout fresh34 &
scripts/eval_sets.sh "$1" "$2" fresh42 fresh40 fresh41 &
wait
