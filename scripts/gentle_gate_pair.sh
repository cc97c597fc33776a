#!/usr/bin/env bash
# The gentle switch (`--gentle-acceleration 0.5`, the fast_ramp detector's stored threshold) on
# the fast_ramp stack with one behavior transformer, paired with its run without a gate, grid
# shards 0 to LAST (default 1). Runs what is missing (each shard resumable), then writes JSON and
# prints the table.
# Usage: [LAST=N] scripts/gentle_gate_pair.sh BEHAVIOR_DIR RUN_PREFIX JSON
#   e.g. scripts/gentle_gate_pair.sh assets/behavior/ensemble39 \
#          results/full_scale_s39_fast_ramp_ensemble39 results/session39/gentle_ensemble39_shards01.json
set -euo pipefail
cd "$(dirname "$0")/.."
behavior=$1; prefix=$2; json=$3
last=${LAST:-1}
for gate in none gentle; do
  out=$prefix
  extra=""
  if [ $gate = gentle ]; then
    out=${prefix}_gentle05_stored
    extra="--gate detector --detector assets/detector/fast_ramp/adversarial --gentle-acceleration 0.5"
  fi
  OUT=$out POLICY=assets/policy/fast_ramp BEHAVIOR=$behavior EXTRA="$extra" \
    scripts/full_scale.sh 0 "$last"
done
shards() { scripts/shard_files.sh "$1" 0 "$last"; }
target/release/examples/eval_interruptions compare \
  --baseline "$(shards "$prefix")" --json "$json" \
  "gentle switch:0.089=$(shards "${prefix}_gentle05_stored")"
