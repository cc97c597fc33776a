#!/usr/bin/env bash
# Session 51: the default transformer (ensemble45) on the new unseen set, paraphrases_fresh51.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=results/session51 scripts/eval_sets.sh ensemble45 assets/behavior/ensemble45 fresh51
