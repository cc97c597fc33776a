#!/usr/bin/env bash
# Session 46: the new unseen set fresh46 for the default (ensemble45) and session 42's
# (ensemble42), one lane each.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OUT=results/session46
scripts/eval_sets.sh ensemble45 assets/behavior/ensemble45 fresh46 &
scripts/eval_sets.sh ensemble42 assets/behavior/ensemble42 fresh46 &
wait
