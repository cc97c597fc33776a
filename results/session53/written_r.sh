#!/usr/bin/env bash
# Session 53 (second part): written53 taught again, with the recipe and seed of
# results/session53/written.sh, by this session's code: every written wording is taught in this
# session's reading form (sentence ends as commas, more connectives, the context left out by
# ilc_behavior::lexicon::without_context). It is not the lost written53 run (that one taught the
# wordings in the reading form of its moment): held-out loss before the first step 0.379 here,
# 0.393 there. Called written53r.
# The rule, set before any of its results: against written52, both read by this session's
# reader (written52_r), it goes on to the twelve unseen sets of session 52 only if dev53 gains
# more than one standard error per line and dev52 does not lose more than one; it may become the
# default only if the twelve unseen sets then lose no more than one standard error per line, and
# after session 52's checks of a new default (results/session53/ship.sh). The blind test sets
# (fresh52b, fresh53, fresh53c) are reported whatever the outcome and take no part in the rule.
# Usage: results/session53/written_r.sh rule|unseen|blind
set -euo pipefail
cd "$(dirname "$0")/../.."
[ -e runs/written53r_s40/behavior.safetensors ] || {
  echo "train first: results/session53/written.sh, then mv runs/written53_s40 runs/written53r_s40" >&2
  exit 1
}
case $1 in
  rule) sets=(dev53 dev52) ;;
  unseen) sets=(fresh51 fresh48 fresh45 fresh43 fresh42 fresh41 heldout fresh34 fresh40 fresh46 fresh44 fresh52) ;;
  blind) sets=(fresh52b fresh53 fresh53c) ;;
  *) echo "rule, unseen or blind" >&2; exit 1 ;;
esac
OUT=results/session53 results/session52/candidate.sh written53r runs/written53r_s40 "${sets[@]}"
python3 results/session53/compare.py written52_r written53r
