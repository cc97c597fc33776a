#!/usr/bin/env bash
# Session 41: session 40's distillation (results/session40/distill.sh) with every wide wording
# keeping the teacher's own code of it, so that only the broad verbs move the encoder.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-runs/keep41} results/session40/distill.sh --keep-wide-codes
