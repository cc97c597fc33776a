#!/usr/bin/env bash
# The demonstrations the default transformer (assets/behavior/ppo_finetune_averaged) was trained
# on, executed by the default policy (assets/policy/ppo_finetune_averaged): session 11's sets and
# seed (4,000 of every category, then 4,000 more compositions), and 4,000 compositions beyond
# those (generated in session 18, not trained on yet). About 37 min on 2 threads.
set -euo pipefail
cd "$(dirname "$0")/.."
demos=target/release/examples/generate_demos
policy=assets/policy/ppo_finetune_averaged
"$demos" --policy "$policy" --count 4000 --seed 8 --out runs/demos4000_avg
"$demos" --policy "$policy" --seed 8 --first 4000 --count 16000 --category composition --out runs/comp8_avg
"$demos" --policy "$policy" --seed 8 --first 16000 --count 28000 --category composition --out runs/comp8b_avg
