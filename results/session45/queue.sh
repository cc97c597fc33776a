#!/usr/bin/env bash
# Session 45, after the undiluted soup's four development sets: the new set fresh45 for the
# default and the soup (one lane each), then session 43's manners distillation with four times
# the parallel compositions (PARALLEL=2400, seed 40: runs/par45_s40, about 15 min on both
# cores), then the mixed-direction parallels for it and for its 600-parallel twin
# runs/manner44_s40.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OUT=results/session45
scripts/eval_sets.sh ensemble42 assets/behavior/ensemble42 fresh45 &
scripts/eval_sets.sh soup44 runs/manner44_soup fresh45 &
wait
[ -e runs/par45_s40/behavior.safetensors ] ||
  OUT=runs/par45_s40 SEED=40 PARALLEL=2400 results/session43/distill.sh
cp runs/par45_s40/distillation.csv results/session45/par45_s40_distillation.csv
for name in manner44_s40 par45_s40; do
  results/session44/mixed_parallels.sh "runs/$name" "$name" > "results/session45/mixed_parallels_$name.txt"
done
