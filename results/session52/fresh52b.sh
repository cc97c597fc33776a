#!/usr/bin/env bash
# Session 52: the second blind set, paraphrases_fresh52b (written from a prompt without the
# first's speaker list), with written52 and ensemble45 in the reading form, and ensemble45 as
# typed; two lanes.
set -euo pipefail
cd "$(dirname "$0")/../.."
( results/session52/candidate.sh written52 assets/behavior/written52 fresh52b
  OUT=results/session52 scripts/eval_sets.sh ensemble45 assets/behavior/ensemble45 fresh52b ) &
results/session52/candidate.sh reading52 assets/behavior/ensemble45 fresh52b &
wait
