#!/usr/bin/env bash
# Session 39: eval_generalization of one behavior folder on paraphrase sets (scripts/eval_sets.sh).
# Usage: results/session39/eval_sets.sh NAME FOLDER SET... (SET: dev dev2 dev3 dev4 heldout fresh34)
cd "$(dirname "$0")/../.." && OUT=results/session39 exec scripts/eval_sets.sh "$@"
