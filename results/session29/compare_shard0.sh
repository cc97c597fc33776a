#!/usr/bin/env bash
# Session 29: the paper's gate rule and the stop detour at several thresholds on grid shard 0
# (fast_ramp stack, shipped fast_ramp adversarial detector), paired with the run without a gate.
# Writes results/session29/gate_tradeoff_shard0.{png,json} and prints the table.
set -euo pipefail
cd "$(dirname "$0")/../.."
R=results
s0=shard_00_of_64.json
target/release/examples/eval_interruptions compare \
  --baseline $R/full_scale_s28_fast_ramp/$s0 \
  --plot $R/session29/gate_tradeoff_shard0.png --json $R/session29/gate_tradeoff_shard0.json \
  "paper rule:0.5=$R/full_scale_s29_fast_ramp_gate_t0.5_paper/$s0" \
  "paper rule:0.25=$R/full_scale_s29_fast_ramp_gate_t0.25_paper/$s0" \
  "paper rule:0.089=$R/full_scale_s28_fast_ramp_gate3000_stored/$s0" \
  "paper rule:0.089 r10=$R/full_scale_s28_fast_ramp_gate3000_stored_release10/$s0" \
  "stop detour:0.5=$R/full_scale_s29_fast_ramp_gate_t0.5_detour/$s0" \
  "stop detour:0.25=$R/full_scale_s29_fast_ramp_gate_t0.25_detour/$s0" \
  "stop detour:0.089=$R/full_scale_s29_fast_ramp_gate_stored_detour_stop/$s0" \
  "stop detour:0.089 r4=$R/full_scale_s29_fast_ramp_gate_stored_detour_stop_release4/$s0" \
  "stop detour:0.089 r10=$R/full_scale_s29_fast_ramp_gate_stored_detour_stop_release10/$s0"
