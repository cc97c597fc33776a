#!/usr/bin/env bash
# Session 45: the checks the new default, assets/behavior/ensemble45 (session 44's undiluted
# three-seed soup, runs/manner44_soup), gets before it ships: session 42's (the grammar in
# closed loop, the grammar's 40 parallel commands, grid shard 0 with the default policy), the
# demo's scenario without and with the gate, and grid shard 0 of the fast_ramp stack without
# and with the gentle switch, paired.
set -euo pipefail
cd "$(dirname "$0")/../.."
folder=assets/behavior/ensemble45
OUT=results/session45 results/session42/ship_checks.sh ensemble45 $folder
target/release/examples/demo --no-record --behavior $folder > results/session45/demo_ensemble45.txt 2>&1
tail -3 results/session45/demo_ensemble45.txt
LAST=0 scripts/gentle_gate_pair.sh $folder results/full_scale_s45_fast_ramp_ensemble45 \
  results/session45/gentle_ensemble45_shard0.json
