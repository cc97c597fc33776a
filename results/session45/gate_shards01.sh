#!/usr/bin/env bash
# Session 45: the gentle switch on the fast_ramp stack with the default `ensemble45`, paired with
# its run without a gate, grid shards 0-1 (shard 0 ran in results/session45/ship.sh;
# scripts/gentle_gate_pair.sh skips it and runs shard 1).
cd "$(dirname "$0")/../.." && exec scripts/gentle_gate_pair.sh assets/behavior/ensemble45 \
  results/full_scale_s45_fast_ramp_ensemble45 results/session45/gentle_ensemble45_shards01.json
