#!/usr/bin/env bash
# Session 53: a candidate transformer (runs/NAME_s40) as assets/behavior/NAME, and the checks a
# new default transformer gets (session 52's ship.sh): the grammar in closed loop (100 sampled
# instructions per category, 4 trials), the grammar's 40 parallel commands, grid shard 0 with the
# default policy (results/session42/ship_checks.sh), and the demo's scenario.
# Usage: [OUT=DIR] results/session53/ship.sh NAME   (DIR default results/session53)
set -euo pipefail
cd "$(dirname "$0")/../.."
name=$1 out=${OUT:-results/session53}
folder=assets/behavior/$name
mkdir -p "$folder"
cp "runs/${name}_s40/behavior.json" "runs/${name}_s40/behavior.safetensors" "$folder/"
OUT=$out results/session42/ship_checks.sh "$name" "$folder"
target/release/examples/demo --no-record --behavior "$folder" > "$out/demo_$name.txt" 2>&1
tail -3 "$out/demo_$name.txt"
