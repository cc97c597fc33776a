#!/usr/bin/env bash
# Session 43: session 40's distillation (results/session40/distill.sh) without the broad verbs,
# as session 42's default, with session 43's paraphrase generator: walks and side-steps
# sometimes said "without turning" / "keeping your heading", runs "at top speed" (also in a
# walk's phrasing: "head forward at full speed").
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-runs/manner43} BROAD=${BROAD:-0} results/session40/distill.sh "$@"
