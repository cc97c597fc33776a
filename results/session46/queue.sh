#!/usr/bin/env bash
# Session 46, once runs/curved46_s40 has finished: the mixed-direction parallels for it, the
# second seed and the soup (results/session46/distill_seeds.sh), the mixed parallels for the
# soup, then the soup on all thirteen paraphrase sets in two lanes (8 trials each).
set -euo pipefail
cd "$(dirname "$0")/../.."
export OUT=results/session46
cp runs/curved46_s40/distillation.csv results/session46/curved46_s40_distillation.csv
results/session44/mixed_parallels.sh runs/curved46_s40 curved46_s40 > results/session46/mixed_parallels_curved46_s40.txt
results/session46/distill_seeds.sh
cp runs/curved46_s41/distillation.csv results/session46/curved46_s41_distillation.csv
results/session44/mixed_parallels.sh runs/curved46_soup curved46_soup > results/session46/mixed_parallels_curved46_soup.txt
scripts/eval_sets.sh curved46 runs/curved46_soup fresh46 fresh45 fresh44 fresh43 fresh42 heldout dev &
scripts/eval_sets.sh curved46 runs/curved46_soup fresh34 fresh40 fresh41 dev2 dev3 dev4 &
wait
