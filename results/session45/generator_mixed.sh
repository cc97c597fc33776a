#!/usr/bin/env bash
# Session 45: the default transformer on the paraphrase generator's own wordings of the
# mixed-direction parallel form ("... and ... at the same time" / "together") of "step right
# while turning left" and "step left while turning right": the first 16 such draws of 80 per
# instruction (seed 3), 1 trial each. Usage: results/session45/generator_mixed.sh [BEHAVIOR]
set -euo pipefail
cd "$(dirname "$0")/../.."
dir=results/session45
target/release/examples/paraphrase --instruction "step right while turning left" \
  --instruction "step left while turning right" --wordings 80 --seed 3 |
  grep -E "same time|together" | head -16 > $dir/generator_mixed.jsonl
target/release/examples/eval_generalization --behavior "${1:-assets/behavior/ensemble45}" \
  --commands $dir/generator_mixed.jsonl --trials 1 --json $dir/generator_mixed.json | tail -1
