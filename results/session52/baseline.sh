#!/usr/bin/env bash
# Session 52: the default transformer (ensemble45) on the new unseen set, paraphrases_fresh52,
# read whole and with compositions read clause by clause, in two lanes.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=results/session52 scripts/eval_sets.sh ensemble45 assets/behavior/ensemble45 fresh52 &
target/release/examples/eval_generalization --behavior assets/behavior/ensemble45 \
  --commands assets/language/paraphrases_fresh52.jsonl --trials 8 --read-clauses \
  --json results/session52/generalization_fresh52_clauses51.json \
  > results/session52/generalization_fresh52_clauses51.log 2>&1 &
wait
tail -1 results/session52/generalization_fresh52_clauses51.log
