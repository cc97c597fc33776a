#!/usr/bin/env bash
# Session 33: the gentle switch at the stored threshold on grid shards 0-1 (1,280 episodes per
# distribution), beside the paper's rule, paired. Writes results/session33/gentle_shards01.json.
set -euo pipefail
cd "$(dirname "$0")/../.."
R=results
both() { echo "$1/shard_00_of_64.json,$1/shard_01_of_64.json"; }
target/release/examples/eval_interruptions compare \
  --baseline "$(both $R/full_scale_s28_fast_ramp)" --json $R/session33/gentle_shards01.json \
  "paper rule:0.089=$(both $R/full_scale_s28_fast_ramp_gate3000_stored)" \
  "gentle switch:0.089=$(both $R/full_scale_s33_fast_ramp_gentle05_stored)" \
  "gentle switch:0 (every switch)=$(both $R/full_scale_s33_fast_ramp_gentle05_t0)"
