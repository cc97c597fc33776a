#!/usr/bin/env bash
# Session 53: written53b (600 more lines written blind by two helpers from two more prompts:
# a week of situations, two-move commands in scenes; commands said with a reason or context,
# after dev53 showed those read worst) taught with written52 and written53, the recipe of
# results/session53/written.sh otherwise (ensemble45 as teacher and start, --keep-wide-codes,
# every written wording 8 times per epoch, 4 epochs, seed 40). Compositions labelled clause by
# clause with the splitter of this session (sentence ends as commas, more connectives).
# The rule, set before any result of the candidate: against written53 (both read in the reading
# form by session 52's reader, /work/bin52 in this session's runs), it goes on to every set only
# if dev53 gains more than one standard error per line and dev52 does not lose more than one; it
# ships instead of written53 only if, beside that, the twelve unseen sets of session 52 lose no
# more than one standard error per line. The blind test sets (fresh52b, fresh53, fresh53c) take
# no part in the rule.
# Usage: results/session53/written_b.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
out=runs/written53b_s40
[ -e "$out/behavior.safetensors" ] && [ "$(tail -n +2 "$out/distillation.csv" | wc -l)" -ge 4 ] ||
  ./target/release/examples/distill_instructions \
    --behavior assets/behavior/ensemble45 --out "$out" \
    --compositions 3000 --parallel-compositions 600 --wordings 8 --broad-wordings 0 \
    --anchors 4000 --single-gerunds 0.5 --own-repeats 8 --epochs 4 \
    --learning-rate 3e-4 --probe-weight 1.0 --embedding-cache runs/cache40.bin \
    --seed 40 --order-aware-pooling --keep-wide-codes \
    --written-wordings assets/language/written52.jsonl \
    --written-wordings assets/language/written53.jsonl \
    --written-wordings assets/language/written53b.jsonl --written-repeats 8
cp "$out/distillation.csv" results/session53/written53b_s40_distillation.csv
cp "$out/written_unsplit.txt" results/session53/written53b_unsplit.txt
