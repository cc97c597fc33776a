#!/usr/bin/env bash
# Session 42: the gentle switch on the fast_ramp stack with the new default `ensemble42`, paired
# with its run without a gate, grid shard 0 only (scripts/gentle_gate_pair.sh with LAST=0).
cd "$(dirname "$0")/../.." && LAST=0 exec scripts/gentle_gate_pair.sh assets/behavior/ensemble42 \
  results/full_scale_s42_fast_ramp_ensemble42 results/session42/gentle_ensemble42_shard0.json
