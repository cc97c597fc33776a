#!/usr/bin/env bash
# Session 50: the mixed-direction parallel commands ("slide right and turn left at the same
# time", read by every model as step left while turning right) taught 8 times as often
# (`distill_instructions --mixed-parallel-repeats 8`), on session 49's recipe (ensemble45 as
# teacher and start, the curved-turn parallels, single commands keeping their codes), for 3
# epochs instead of 8 (session 49's held-out loss was lowest after epoch 2). Rule, set before the
# run: go on to the fourteen paraphrase sets only if session 44's twelve mixed-direction lines
# gain at least 15 points over ensemble45's 62.14 %; ship only by session 46's rule (the unseen
# lines not worse, all fourteen sets gaining more than a standard error per line).
# Usage: results/session50/mixed_repeats.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
out=runs/mixed50_s40
[ -e "$out/behavior.safetensors" ] && [ "$(tail -n +2 "$out/distillation.csv" | wc -l)" -ge 3 ] ||
  ./target/release/examples/distill_instructions \
    --behavior assets/behavior/ensemble45 --out "$out" \
    --compositions 3000 --parallel-compositions 2400 --wordings 8 --broad-wordings 0 \
    --anchors 4000 --single-gerunds 0.5 --own-repeats 8 --epochs 3 \
    --learning-rate 3e-4 --probe-weight 1.0 --embedding-cache runs/cache40.bin \
    --seed 40 --order-aware-pooling --keep-single-codes --mixed-parallel-repeats 8
cp "$out/distillation.csv" results/session50/mixed50_s40_distillation.csv
OUT=results/session50 results/session44/mixed_parallels.sh "$out" mixed50 \
  > results/session50/mixed_parallels_mixed50.txt
cat results/session50/mixed_parallels_mixed50.txt
