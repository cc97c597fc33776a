#!/usr/bin/env bash
# Session 44: twelve parallel commands of a side-step and a turn, same and opposite directions,
# through eval_generalization (2 trials) with a per-tick trace, and per line the side-step and
# turn the transformer sends on most judged ticks.
# Usage: [OUT=DIR] results/session44/mixed_parallels.sh BEHAVIOR NAME (JSON to OUT, default
# results/session44)
set -euo pipefail
cd "$(dirname "$0")/../.."
behavior=$1; name=$2; dir=results/session44; out=${OUT:-$dir}
trace=$(mktemp)
target/release/examples/eval_generalization --behavior "$behavior" \
  --commands $dir/mixed_parallels.jsonl --trials 2 --trace "$trace" \
  --json "$out/mixed_parallels_$name.json" | tail -1
python3 - "$dir/mixed_parallels.jsonl" "$out/mixed_parallels_$name.json" "$trace" <<'PY'
import collections, csv, json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
accuracy = [l["accuracy"] for l in json.load(open(sys.argv[2]))["lines"]]
sent = collections.defaultdict(collections.Counter)
for row in csv.DictReader(open(sys.argv[3])):
    sent[int(row["line"])][(row["predicted_y"], row["predicted_turn"])] += 1
side = {"0": "right", "1": "none", "2": "left"}
for i, line in enumerate(lines):
    (y, turn), ticks = sent[i].most_common(1)[0]
    share = 100 * ticks / sum(sent[i].values())
    print(f"{100 * accuracy[i]:5.1f} %  sends step {side[y]:5s} turn {side[turn]:5s} on {share:3.0f} % of ticks  "
          f"{line['text']!r} ({line['canonical']})")
PY
rm "$trace"
