#!/usr/bin/env bash
# The result files of grid shards FIRST to LAST of one run, comma-separated, as
# `eval_interruptions compare` takes them.
# Usage: scripts/shard_files.sh RUN_DIR FIRST LAST
set -euo pipefail
for i in $(seq "$2" "$3"); do printf "%s/shard_%02d_of_64.json\n" "$1" "$i"; done | paste -sd,
