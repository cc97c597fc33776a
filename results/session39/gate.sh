#!/usr/bin/env bash
# Session 39: the gentle switch on the fast_ramp stack with the new default transformer
# `ensemble39`, paired with its run without a gate, grid shards 0-1 (scripts/gentle_gate_pair.sh).
cd "$(dirname "$0")/../.." && exec scripts/gentle_gate_pair.sh assets/behavior/ensemble39 \
  results/full_scale_s39_fast_ramp_ensemble39 results/session39/gentle_ensemble39_shards01.json
