#!/usr/bin/env bash
# Session 52: every paraphrase set's reading form and readings without physics (read_clauses),
# the default transformer; output results/session52/readings_all.{json,txt}.
set -euo pipefail
cd "$(dirname "$0")/../.."
args=()
for file in assets/language/paraphrases*.jsonl; do args+=(--commands "$file"); done
target/release/examples/read_clauses "${args[@]}" --json results/session52/readings_all.json \
  | tee results/session52/readings_all.txt
