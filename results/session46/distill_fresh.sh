#!/usr/bin/env bash
# Session 46: session 43's recipe (results/session43/distill.sh) with four times the parallel
# compositions (as runs/par45_s40) and the student encoder started afresh (--fresh-encoder)
# instead of from ensemble39's, at a larger step and for more epochs. OUT, SEED, EPOCHS, LR and
# PARALLEL in the environment override the defaults.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-runs/fresh46_s40} SEED=${SEED:-40} PARALLEL=${PARALLEL:-2400} EPOCHS=${EPOCHS:-16} \
  LR=${LR:-1e-3} results/session43/distill.sh --fresh-encoder "$@"
