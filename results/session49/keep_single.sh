#!/usr/bin/env bash
# Session 49: session 46's curved-path parallels taught to the default (ensemble45 as teacher
# and start) while every primitive and constrained instruction's wordings keep the teacher's
# own codes (`--keep-single-codes`, new): sessions 46-47 found the curve wordings moving what
# "toward the right" means for a side-step, which cost the primitives. Session 43's recipe
# otherwise (PARALLEL=2400 as session 46), one seed (40), 8 epochs; then the mixed-direction
# lines and all fourteen paraphrase sets in two lanes, and the pairs against the default.
# The rule, set before the results (session 46's): it ships if the unseen lines are not worse
# and all fourteen sets gain more than a standard error per line.
# Usage: results/session49/keep_single.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
out=runs/single49_s40
[ -e "$out/behavior.safetensors" ] && [ "$(tail -n +2 "$out/distillation.csv" | wc -l)" -ge 8 ] ||
  ./target/release/examples/distill_instructions \
    --behavior assets/behavior/ensemble45 --out "$out" \
    --compositions 3000 --parallel-compositions 2400 --wordings 8 --broad-wordings 0 \
    --anchors 4000 --single-gerunds 0.5 --own-repeats 8 --epochs 8 \
    --learning-rate 3e-4 --probe-weight 1.0 --embedding-cache runs/cache40.bin \
    --seed 40 --order-aware-pooling --keep-single-codes
cp "$out/distillation.csv" results/session49/single49_s40_distillation.csv
export OUT=results/session49
results/session44/mixed_parallels.sh "$out" single49 > results/session49/mixed_parallels_single49.txt
scripts/eval_sets.sh single49 "$out" fresh48 fresh46 fresh45 fresh44 fresh43 fresh42 heldout &
scripts/eval_sets.sh single49 "$out" fresh34 fresh40 fresh41 dev dev2 dev3 dev4 &
wait
DIR=results/session49 CAND_fresh48=results/session49/generalization_fresh48_single49.json \
  results/session46/compare.sh single49 > results/session49/compare_single49.txt
tail -12 results/session49/compare_single49.txt
