#!/usr/bin/env bash
# Session 50: session 44's measurement, re-run. Embeds each mixed-direction parallel command
# ("slide right and turn left at the same time") with the shipped transformers' order-aware
# pooling beside its swap, and prints the cosine of the two mean blocks and of the two
# half-difference blocks (ilc_language::Pooling::MeanAndHalfDifference). The "while" forms and a
# pair of constrained side-steps, which the transformer tells apart, are for comparison.
# Output: results/session50/mixed_binding.txt
# Usage: results/session50/mixed_binding.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
pairs=$(mktemp)
cat > "$pairs" <<'JSONL'
{"text": "slide right and turn left at the same time"}
{"text": "slide left and turn right at the same time"}
{"text": "step right and turn left at the same time"}
{"text": "step left and turn right at the same time"}
{"text": "move rightward and spin left at the same time"}
{"text": "move leftward and spin right at the same time"}
{"text": "slide right while turning left"}
{"text": "slide left while turning right"}
{"text": "step right while turning left"}
{"text": "step left while turning right"}
{"text": "step right for 3 seconds"}
{"text": "step left for 3 seconds"}
JSONL
target/release/examples/embed --input "$pairs" --order-aware-pooling 2>/dev/null | python3 -c '
import json, math, sys
rows = [json.loads(line) for line in sys.stdin]
def cos(a, b):
    return sum(x * y for x, y in zip(a, b)) / math.sqrt(sum(x * x for x in a) * sum(y * y for y in b))
print("cosine with the swap: mean block, half-difference block, text")
for one, swap in zip(rows[::2], rows[1::2]):
    a, b = one["embedding"], swap["embedding"]
    h, text = len(a) // 2, one["text"]
    print(f"{cos(a[:h], b[:h]):.4f}  {cos(a[h:], b[h:]):.4f}  {text}")
' | tee results/session50/mixed_binding.txt
rm "$pairs"
