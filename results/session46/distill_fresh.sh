#!/usr/bin/env bash
# Session 46: session 43's recipe (results/session43/distill.sh) with four times the parallel
# compositions (as runs/par45_s40) and the student encoder started afresh (--fresh-encoder)
# instead of from ensemble39's, at a larger step and for more epochs. OUT, SEED, EPOCHS, LR and
# PARALLEL in the environment override the defaults. Session 46 stopped the run after 9 of its
# 16 epochs (held-out loss 0.52 against 0.30 for a start from the teacher) and measured the
# mixed parallels on the epoch-8 weights (runs/fresh46_s40_e8; EPOCHS=8 gives the same, the
# step size being constant).
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-runs/fresh46_s40} SEED=${SEED:-40} PARALLEL=${PARALLEL:-2400} EPOCHS=${EPOCHS:-16} \
  LR=${LR:-1e-3} results/session43/distill.sh --fresh-encoder "$@"
