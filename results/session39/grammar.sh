#!/usr/bin/env bash
# Session 39: the grammar in closed loop, 100 sampled instructions per category, 4 trials
# (scripts/eval_grammar.sh).
# Usage: results/session39/grammar.sh NAME FOLDER
cd "$(dirname "$0")/../.." && OUT=results/session39 exec scripts/eval_grammar.sh "$@"
