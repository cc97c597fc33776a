#!/usr/bin/env bash
# Session 53: written53 (1,052 more lines written blind by three helpers from three differently
# worded prompts: forty people, commands in context, two-move commands; results/session53/
# prompts.md) taught with written52 to the default's teacher, session 52's recipe otherwise
# (ensemble45 as teacher and start, --keep-wide-codes, every written wording 8 times per epoch,
# 4 epochs, seed 40). Compositions are taught clause by clause as the stack reads them
# (ilc_behavior::clauses::labelled_clauses), whole where they do not split.
# The rule, set before any result of the candidate: it goes on to every set only if dev53 (a
# blind development set from a fourth prompt, not taught) gains more than one standard error per
# line over written52, both read in the reading form, and dev52 does not lose more than one; it
# ships as the default only if, beside that, the twelve unseen sets of session 52 lose no more
# than one standard error per line. fresh52b and fresh53 (the blind test sets) are reported
# whatever the outcome and take no part in the rule.
# Usage: results/session53/written.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
out=runs/written53_s40
[ -e "$out/behavior.safetensors" ] && [ "$(tail -n +2 "$out/distillation.csv" | wc -l)" -ge 4 ] ||
  ./target/release/examples/distill_instructions \
    --behavior assets/behavior/ensemble45 --out "$out" \
    --compositions 3000 --parallel-compositions 600 --wordings 8 --broad-wordings 0 \
    --anchors 4000 --single-gerunds 0.5 --own-repeats 8 --epochs 4 \
    --learning-rate 3e-4 --probe-weight 1.0 --embedding-cache runs/cache40.bin \
    --seed 40 --order-aware-pooling --keep-wide-codes \
    --written-wordings assets/language/written52.jsonl \
    --written-wordings assets/language/written53.jsonl --written-repeats 8
cp "$out/distillation.csv" results/session53/written53_s40_distillation.csv
cp "$out/written_unsplit.txt" results/session53/written53_unsplit.txt
