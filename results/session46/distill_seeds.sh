#!/usr/bin/env bash
# Session 46: session 43's recipe (results/session43/distill.sh) with four times the parallel
# compositions (PARALLEL=2400, as runs/par45_s40) and the curved-path turns of parallel
# compositions (`paraphrase::curved_path_turns`, new), two seeds, their weights averaged (a
# soup of the two students, as session 44's three-seed runs/manner44_soup). About 15 min a seed
# on both cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
for seed in 40 41; do
  [ -e "runs/curved46_s$seed/behavior.safetensors" ] ||
    SEED=$seed PARALLEL=2400 OUT=runs/curved46_s$seed results/session43/distill.sh
done
interpolate=target/release/examples/interpolate_behavior
$interpolate --from runs/curved46_s40 --to runs/curved46_s41 --fraction 0.5 --out runs/curved46_soup
