#!/usr/bin/env bash
# Session 52: 757 paraphrases of the single instructions written blind by two helpers (800 lines,
# 43 that repeat a line of an evaluation set dropped; assets/language/written52.jsonl) taught to
# the default transformer's instruction encoder (ensemble45 as teacher and start), each in the
# stack's reading form, 8 times per epoch, while every generator wording keeps the teacher's
# code of it (--keep-wide-codes: only the written wordings move); session 43's recipe otherwise,
# 4 epochs, seed 40. Then the development set dev52 and the unseen fresh52.
# The rule, set before any result of the candidate: it goes on to every set only if dev52 (not
# taught) gains more than one standard error per line over ensemble45, both read in the reading
# form; it ships as the default only if, beside that, the twelve unseen sets (fresh52 among
# them) are not worse per line.
# Usage: results/session52/written.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
out=runs/written52_s40
[ -e "$out/behavior.safetensors" ] && [ "$(tail -n +2 "$out/distillation.csv" | wc -l)" -ge 4 ] ||
  ./target/release/examples/distill_instructions \
    --behavior assets/behavior/ensemble45 --out "$out" \
    --compositions 3000 --parallel-compositions 600 --wordings 8 --broad-wordings 0 \
    --anchors 4000 --single-gerunds 0.5 --own-repeats 8 --epochs 4 \
    --learning-rate 3e-4 --probe-weight 1.0 --embedding-cache runs/cache40.bin \
    --seed 40 --order-aware-pooling --keep-wide-codes \
    --written-wordings assets/language/written52.jsonl --written-repeats 8
cp "$out/distillation.csv" results/session52/written52_s40_distillation.csv
