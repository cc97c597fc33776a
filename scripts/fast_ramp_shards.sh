#!/usr/bin/env bash
# Grid shards FIRST to LAST of the fast_ramp stack (assets/policy/fast_ramp) with the default
# transformer (assets/behavior/ensemble45) into OUT, with the eval_interruptions options EXTRA
# (a gate; "" for none). Resumable: scripts/full_scale.sh skips the shards already in OUT.
# Usage: scripts/fast_ramp_shards.sh OUT "EXTRA" FIRST LAST
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=$1 POLICY=assets/policy/fast_ramp BEHAVIOR=assets/behavior/ensemble45 EXTRA=$2 \
  scripts/full_scale.sh "$3" "$4"
