#!/usr/bin/env bash
# Session 33: the gentle switch (`--gentle-acceleration 0.5`) at several thresholds on grid
# shard 0 (fast_ramp stack, shipped fast_ramp adversarial detector), beside the paper's rule,
# paired with the run without a gate. Writes results/session33/gentle_shard0.{png,json} and
# prints the table.
set -euo pipefail
cd "$(dirname "$0")/../.."
R=results
s0=shard_00_of_64.json
target/release/examples/eval_interruptions compare \
  --baseline $R/full_scale_s28_fast_ramp/$s0 \
  --plot $R/session33/gentle_shard0.png --json $R/session33/gentle_shard0.json \
  "paper rule:0.5=$R/full_scale_s29_fast_ramp_gate_t0.5_paper/$s0" \
  "paper rule:0.25=$R/full_scale_s29_fast_ramp_gate_t0.25_paper/$s0" \
  "paper rule:0.089=$R/full_scale_s28_fast_ramp_gate3000_stored/$s0" \
  "gentle switch:0.5=$R/full_scale_s33_fast_ramp_gentle05_t0.5/$s0" \
  "gentle switch:0.25=$R/full_scale_s33_fast_ramp_gentle05_t0.25/$s0" \
  "gentle switch:0.089=$R/full_scale_s33_fast_ramp_gentle05_stored/$s0" \
  "gentle switch:0.02=$R/full_scale_s33_fast_ramp_gentle05_t002/$s0" \
  "gentle switch:0 (every switch)=$R/full_scale_s33_fast_ramp_gentle05_t0/$s0" \
  "gentle switch, whole instruction:0.089=$R/full_scale_s33_fast_ramp_gentle05_whole_stored/$s0"
