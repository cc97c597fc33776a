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
#
# With the argument b: written53b (600 more lines written blind by two helpers from two more
# prompts: a week of situations, two-move commands in scenes; commands said with a reason or context,
# after dev53 showed those read worst) taught with written52 and written53, the recipe of
# results/session53/written.sh otherwise (ensemble45 as teacher and start, --keep-wide-codes,
# every written wording 8 times per epoch, 4 epochs, seed 40). Compositions labelled clause by
# clause with the splitter of this session (sentence ends as commas, more connectives).
# The rule, set before any result of the candidate: against written53 (both read in the reading
# form by session 52's reader, /work/bin52 in this session's runs), it goes on to every set only
# if dev53 gains more than one standard error per line and dev52 does not lose more than one; it
# ships instead of written53 only if, beside that, the twelve unseen sets of session 52 lose no
# more than one standard error per line. The blind test sets (fresh52b, fresh53, fresh53c) take
# no part in the rule. (Not trained in session 53; written53's weights were lost, and this
# session's code teaches every written wording in another reading form: results/session53/
# written_r.sh.)
#
# With the argument a (session 54): written53a, the recipe of written53 (written52 and written53
# taught) with every composition said canonically anchored at the teacher's code as well
# (distill_instructions --canonical-anchors); its rule is in results/session54/written_a.sh.
# With the argument ab (session 56): written53ab, written53b's lines with written53a's canonical
# anchors; its rule is in results/session56/written_ab.sh.
# With the argument 57 (session 57): written57, written53ab's recipe with written57's 800 lines
# (written blind, how a move is to be done and commands in context) taught as well; its rule is
# in results/session57/written57.sh, and its loss curve and unsplit lines go to results/session57.
# With the argument 58 (session 58): written58, written57's recipe with written58's 799 lines
# (written blind: timed or counted moves in context, two-move commands with timed parts) taught
# as well; its rule is in results/session58/written58.sh, its records go to results/session58.
# Usage: [OUT_DIR=DIR] results/session53/written.sh [a|b|ab|57|58]   (output runs/written53_s40,
# runs/written53a_s40, runs/written53b_s40 or runs/written53ab_s40 unless OUT_DIR is set; a second run to another DIR
# checks that training is bit for bit the same: cmp the two behavior.safetensors)
set -euo pipefail
cd "$(dirname "$0")/../.."
case ${1:-} in '' | a | b | ab | 57 | 58) ;; *) echo "usage: $0 [a|b|ab|57|58]" >&2; exit 1 ;; esac
name=written53${1:-} record=results/session53
[ "${1:-}" = 57 ] && name=written57 record=results/session57
[ "${1:-}" = 58 ] && name=written58 record=results/session58
out=${OUT_DIR:-runs/${name}_s40}
options=(--written-wordings assets/language/written52.jsonl --written-wordings assets/language/written53.jsonl)
[[ "${1:-}" = *b || "${1:-}" = 5[78] ]] && options+=(--written-wordings assets/language/written53b.jsonl)
[[ "${1:-}" = a* || "${1:-}" = 5[78] ]] && options+=(--canonical-anchors)
[[ "${1:-}" = 5[78] ]] && options+=(--written-wordings assets/language/written57.jsonl)
[ "${1:-}" = 58 ] && options+=(--written-wordings assets/language/written58.jsonl)
[ -e "$out/behavior.safetensors" ] && [ "$(tail -n +2 "$out/distillation.csv" | wc -l)" -ge 5 ] ||
  ./target/release/examples/distill_instructions \
    --behavior assets/behavior/ensemble45 --out "$out" \
    --compositions 3000 --parallel-compositions 600 --wordings 8 --broad-wordings 0 \
    --anchors 4000 --single-gerunds 0.5 --own-repeats 8 --epochs 4 \
    --learning-rate 3e-4 --probe-weight 1.0 --embedding-cache runs/cache40.bin \
    --seed 40 --order-aware-pooling --keep-wide-codes \
    "${options[@]}" --written-repeats 8
cp "$out/distillation.csv" $record/${name}_s40_distillation.csv
cp "$out/written_unsplit.txt" $record/${name}_unsplit.txt
