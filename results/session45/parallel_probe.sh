#!/usr/bin/env bash
# Session 45: the linear readout of results/session45/parallel_probe.py. The generator's 150
# wordings of each of 30 parallel instructions (5 translations x 2 turns, unconstrained, for 3
# seconds, for 2 steps), against the hand-written parallel lines: session 44's twelve
# mixed-direction ones and every parallel line of the paraphrase sets. PYTHON names a Python
# with numpy (default /tmp/venv/bin/python; see scripts/embed_numpy.py).
set -euo pipefail
cd "$(dirname "$0")/../.."
dir=results/session45; tmp=$(mktemp -d)
for t in "walk forward" "walk backward" "step left" "step right" "run forward"; do
  for r in "turning left" "turning right"; do
    for c in "" " for 3 seconds" " for 2 steps"; do echo "$t$c while $r"; done
  done
done > "$tmp/instructions.txt"
target/release/examples/paraphrase --instructions "$tmp/instructions.txt" --wordings 150 \
  --seed 7 > "$tmp/wordings.jsonl"
python3 - results/session44/mixed_parallels.jsonl assets/language/paraphrases*.jsonl \
  > "$dir/parallel_probe_novel.jsonl" <<'PY'
import json, sys
seen = set()
for path in sys.argv[1:]:
    for line in open(path):
        if line.strip() and " while " in json.loads(line)["canonical"]:
            text = json.loads(line)["text"]
            if text not in seen:
                seen.add(text)
                print(line.strip())
PY
cat "$tmp/wordings.jsonl" "$dir/parallel_probe_novel.jsonl" |
  target/release/examples/embed --order-aware-pooling > "$tmp/embeddings.jsonl"
"${PYTHON:-/tmp/venv/bin/python}" $dir/parallel_probe.py "$tmp/wordings.jsonl" \
  "$dir/parallel_probe_novel.jsonl" "$tmp/embeddings.jsonl"
rm -r "$tmp"
