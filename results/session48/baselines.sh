#!/usr/bin/env bash
# Session 48: the new unseen set fresh48 (written before any model ran on it) for the default
# (ensemble45), the candidates of session 46 (curved46 soup, mix46; runs/, rebuilt by
# results/session46/distill_seeds.sh and mix.sh) and session 42's default (ensemble42), two
# lanes.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OUT=results/session48
{ scripts/eval_sets.sh ensemble45 assets/behavior/ensemble45 fresh48
  scripts/eval_sets.sh curved46 runs/curved46_soup fresh48; } &
{ scripts/eval_sets.sh ensemble42 assets/behavior/ensemble42 fresh48
  scripts/eval_sets.sh mix46 runs/mix46 fresh48; } &
wait
