#!/usr/bin/env bash
# Session 42: session 40's distillation (results/session40/distill.sh) with session 42's
# paraphrase generator: turns on the spot only in the broad bank (no "veer", "bear", "arc"),
# step counts said first ("three steps to the left"), counts without "for" ("a second"),
# a repeated verb left out of a sequence's second part ("turn left, then right"), and
# "right now" / "right here" as suffixes.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-runs/vocab42} results/session40/distill.sh "$@"
