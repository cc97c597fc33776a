#!/usr/bin/env bash
# Session 52: the default transformer of session 51 (ensemble45) with every command read as the
# stack reads it (eval_generalization --read-clauses: the reading form of ilc_behavior::lexicon,
# tidy and in taught words, and compositions clause by clause), 8 trials, on every paraphrase
# set, in two lanes (candidate.sh). Output: results/session52/generalization_SET_reading52.{json,log}.
# Usage: results/session52/reading.sh [SET...]   (default: all seventeen sets)
set -euo pipefail
cd "$(dirname "$0")/../.."
sets=("$@")
[ ${#sets[@]} -gt 0 ] || sets=(fresh52 dev52 fresh51 heldout fresh34 fresh40 fresh41 fresh42 fresh43 fresh44 fresh45 fresh46 fresh48 dev dev2 dev3 dev4)
results/session52/candidate.sh reading52 assets/behavior/ensemble45 "${sets[@]}"
