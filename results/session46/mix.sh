#!/usr/bin/env bash
# Session 46: halfway between the default (ensemble45, session 44's three-seed soup) and the
# curved-path soup (runs/curved46_soup, results/session46/distill_seeds.sh): a soup of all five
# students, runs/mix46, on all thirteen paraphrase sets in two lanes (8 trials each), then the
# mixed-direction parallels for it and for ensemble45.
set -euo pipefail
cd "$(dirname "$0")/../.."
target/release/examples/interpolate_behavior --from assets/behavior/ensemble45 \
  --to runs/curved46_soup --fraction 0.5 --out runs/mix46
export OUT=results/session46
scripts/eval_sets.sh mix46 runs/mix46 fresh46 fresh45 fresh44 fresh43 fresh42 heldout dev &
scripts/eval_sets.sh mix46 runs/mix46 fresh34 fresh40 fresh41 dev2 dev3 dev4 &
wait
results/session46/compare.sh mix46 > results/session46/compare_mix46.txt
for model in "assets/behavior/ensemble45 ensemble45" "runs/mix46 mix46"; do
  set -- $model
  results/session44/mixed_parallels.sh "$1" "$2" > "results/session46/mixed_parallels_$2.txt"
done
