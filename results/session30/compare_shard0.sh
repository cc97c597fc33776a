#!/usr/bin/env bash
# Session 30: the paper's gate rule with the fast_ramp detectors of 3,000, 4,000 and 6,000
# episodes per distribution at two or three thresholds on grid shard 0 (fast_ramp stack), paired with
# the run without a gate. Writes results/session30/detector_size_shard0.{png,json}.
set -euo pipefail
cd "$(dirname "$0")/../.."
R=results
s0=shard_00_of_64.json
target/release/examples/eval_interruptions compare \
  --baseline $R/full_scale_s28_fast_ramp/$s0 \
  --plot $R/session30/detector_size_shard0.png --json $R/session30/detector_size_shard0.json \
  "3000 episodes:0.5=$R/full_scale_s29_fast_ramp_gate_t0.5_paper/$s0" \
  "3000 episodes:0.25=$R/full_scale_s29_fast_ramp_gate_t0.25_paper/$s0" \
  "3000 episodes:0.089=$R/full_scale_s28_fast_ramp_gate3000_stored/$s0" \
  "4000 episodes:0.5=$R/full_scale_s30_fast_ramp_gate4000_t0.5/$s0" \
  "4000 episodes:0.25=$R/full_scale_s30_fast_ramp_gate4000_t0.25/$s0" \
  "4000 episodes:0.117=$R/full_scale_s29_fast_ramp_gate4000_stored/$s0" \
  "6000 episodes:0.5=$R/full_scale_s30_fast_ramp_gate6000_t0.5/$s0" \
  "6000 episodes:0.023=$R/full_scale_s30_fast_ramp_gate6000_stored/$s0"
