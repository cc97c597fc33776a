#!/usr/bin/env bash
# Session 43: the gentle switch on the fast_ramp stack with the default `ensemble42`, paired with
# its run without a gate, grid shards 0-1 (shard 0 is session 42's run; scripts/gentle_gate_pair.sh
# skips it and runs shard 1).
cd "$(dirname "$0")/../.." && exec scripts/gentle_gate_pair.sh assets/behavior/ensemble42 \
  results/full_scale_s42_fast_ramp_ensemble42 results/session43/gentle_ensemble42_shards01.json
