#!/usr/bin/env bash
# Session 47: what `ensemble45` and the halfway candidate (runs/mix46, results/session46/mix.sh)
# send for the two rightward side-steps the candidates lose ("make six steps towards the right
# side", "side-step toward your right hand"): 2 trials traced, then per line and model the
# (x, y, turn) classes sent and on how many judged ticks (class 0 = negative: right / backward,
# 1 = zero, 2 = positive: left / forward for y and turn; x classes -0.8, 0, 0.8, 2.0).
set -euo pipefail
cd "$(dirname "$0")/../.."
lines=$(mktemp); trace=$(mktemp); json=$(mktemp)
grep -h -E '"(make six steps towards the right side|side-step toward your right hand)"' \
  assets/language/*.jsonl > "$lines"
for model in assets/behavior/ensemble45 runs/mix46; do
  target/release/examples/eval_generalization --behavior "$model" --commands "$lines" \
    --trials 2 --trace "$trace" --json "$json" | tail -1
  python3 - "$lines" "$trace" "$model" <<'PY'
import collections, csv, json, sys
texts = [json.loads(l)["text"] for l in open(sys.argv[1])]
sent = collections.defaultdict(collections.Counter)
for row in csv.DictReader(open(sys.argv[2])):
    sent[int(row["line"])][(row["predicted_x"], row["predicted_y"], row["predicted_turn"])] += 1
for i, text in enumerate(texts):
    print(f"{sys.argv[3]}  {text!r}: " + ", ".join(f"(x, y, turn) = {k}: {n} ticks" for k, n in sent[i].most_common()))
PY
done
rm "$lines" "$trace" "$json"
