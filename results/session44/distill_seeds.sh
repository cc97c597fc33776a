#!/usr/bin/env bash
# Session 44: session 43's manners distillation (results/session43/distill.sh) with three seeds,
# their weights averaged (a soup of the three students), then moved halfway from ensemble39 as
# ensemble42 was: runs/seeds44_50. Each distillation is about 14.5 min on both cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
for seed in 40 41 42; do
  [ -e "runs/manner44_s$seed/behavior.safetensors" ] ||
    SEED=$seed OUT=runs/manner44_s$seed results/session43/distill.sh
done
interpolate=target/release/examples/interpolate_behavior
$interpolate --from runs/manner44_s40 --to runs/manner44_s41 --fraction 0.5 --out runs/manner44_s4041
$interpolate --from runs/manner44_s4041 --to runs/manner44_s42 --fraction 0.3333333333 --out runs/manner44_soup
$interpolate --from assets/behavior/ensemble39 --to runs/manner44_soup --fraction 0.5 --out runs/seeds44_50
