#!/usr/bin/env bash
# Session 56: this session's clause reader (a clause of a composition is read as the nearest
# single instruction its words admit: ilc_behavior::clauses::WordCues, "turn to your left toward
# the pigpen" a turn, "stop right on the line" a stop, "slide sideways" a side-step, "jog" not a
# walk, "a normal walk" not a run) against session 53's, for one transformer, on every
# paraphrase set: the lines whose reading changes (read_clauses with both binaries) are rerun with
# this session's eval_generalization --lines (the seeds of a run of the whole set) and merged
# into that transformer's runs by session 53's reader (NAME_r, or BASE) as NAME_w. A line whose reading
# does not change scores the same under both readers (the same embedding, the same seeds). The
# reading compared is the text that drives the transformer (read_clauses' to_transformer since
# session 59; before, the composition read, read_as, or else the reading form).
# Usage: [BASE=RUN] [OUT=DIR] results/session56/reader.sh NAME FOLDER OLD_BIN_DIR SET...
#   (output DIR/generalization_SET_NAME_w.json, DIR results/session56 unless OUT is set; session
#   57 reused this script with OUT=results/session57 for its readers, and NEW=DIR for binaries
#   built elsewhere than target/release/examples)
#   (OLD_BIN_DIR, e.g. runs/bin55 (binaries find MuJoCo two folders up), holds session 55's read_clauses;
#   results/session53/ or session56/generalization_SET_RUN.json must exist for every SET, RUN being
#   BASE, by default NAME_r)
#
# The rule for this reader, set here before any of its results: with written52 (the default),
# it ships if dev53 gains more than one standard error per line, dev52 and the older development
# sets (dev, dev2, dev3, dev4) together lose at most 0.5 points per line, and the twelve unseen
# sets of session 52 lose at most 0.5 points per line. The blind test sets (fresh52b, fresh53,
# fresh53c) are reported either way and take no part in it.
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1 folder=$2 old=$3 out=${OUT:-results/session56} new=${NEW:-target/release/examples}
shift 3
for set in "$@"; do
  file=assets/language/paraphrases_$set.jsonl
  [ "$set" = dev ] && file=assets/language/paraphrases.jsonl
  "$old/read_clauses" --behavior "$folder" --commands "$file" --json "runs/read_old_$set.json" > /dev/null 2>&1
  "$new/read_clauses" --behavior "$folder" --commands "$file" --json "runs/read_new_$set.json" > /dev/null 2>&1
  lines=$(python3 -c "
import json
old = json.load(open('runs/read_old_$set.json'))['lines']
new = json.load(open('runs/read_new_$set.json'))['lines']
said = lambda x: x.get('to_transformer') or x['read_as'] or x['reading_form']
print(','.join(str(k + 1) for k, (a, b) in enumerate(zip(old, new)) if said(a) != said(b)))")
  base=$(ls results/session5[3-9]/generalization_${set}_${BASE:-${name}_r}.json | tail -1)
  merged=$out/generalization_${set}_${name}_w.json
  if [ -z "$lines" ]; then
    cp "$base" "$merged"
    echo "$set: no reading changes"
    continue
  fi
  "$new/eval_generalization" --behavior "$folder" --commands "$file" \
    --trials 8 --read-clauses --lines "$lines" --json "runs/lines_${set}_$name.json" > /dev/null 2>&1
  python3 results/session53/merge_lines.py "$base" "runs/lines_${set}_$name.json" "$merged"
  echo "$set: lines $lines rerun"
done
