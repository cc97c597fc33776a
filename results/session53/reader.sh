#!/usr/bin/env bash
# Session 53: this session's reader (sentence ends as commas, more sequence connectives;
# ilc_behavior::clauses) against session 52's, for one transformer, on every paraphrase set:
# the lines whose reading changes (reading form or composition read as; read_clauses with both
# binaries) are rerun with this session's eval_generalization --lines (the same seeds as in a
# run of the whole set), and merged into that transformer's runs by session 52's reader
# (results/session53/merge_lines.py) as NAME_r. A line whose reading does not change scores the
# same under both readers (the same embedding, the same seeds).
# Usage: results/session53/reader.sh NAME FOLDER OLD_BIN_DIR SET...
#   (OLD_BIN_DIR holds session 52's read_clauses; the runs NAME of every SET must exist)
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1 folder=$2 old=$3
shift 3
export LD_LIBRARY_PATH=$PWD/.deps/mujoco/lib
for set in "$@"; do
  file=assets/language/paraphrases_$set.jsonl
  [ "$set" = dev ] && file=assets/language/paraphrases.jsonl
  "$old/read_clauses" --behavior "$folder" --commands "$file" --json "runs/read_old_$set.json" > /dev/null 2>&1
  target/release/examples/read_clauses --behavior "$folder" --commands "$file" --json "runs/read_new_$set.json" > /dev/null 2>&1
  lines=$(python3 -c "
import json, sys
old = json.load(open('runs/read_old_$set.json'))['lines']
new = json.load(open('runs/read_new_$set.json'))['lines']
print(','.join(str(k + 1) for k, (a, b) in enumerate(zip(old, new))
               if (a['reading_form'], a['read_as']) != (b['reading_form'], b['read_as'])))")
  base=$(ls results/session5[23]/generalization_${set}_$name.json | tail -1)
  merged=results/session53/generalization_${set}_${name}_r.json
  if [ -z "$lines" ]; then
    cp "$base" "$merged"
    echo "$set: no reading changes"
    continue
  fi
  target/release/examples/eval_generalization --behavior "$folder" --commands "$file" \
    --trials 8 --read-clauses --lines "$lines" --json "runs/lines_${set}_$name.json" > /dev/null 2>&1
  python3 results/session53/merge_lines.py "$base" "runs/lines_${set}_$name.json" "$merged"
  echo "$set: lines $lines rerun"
done
# The rule for this session's reader, set before any of its results: it ships if, with the
# transformer that ships, dev53 gains more than one standard error per line and dev52 and the
# older development sets (dev, dev2, dev3, dev4) lose no more than one; and the twelve unseen
# sets of session 52 lose no more than one. The blind test sets are reported either way.
