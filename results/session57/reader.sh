#!/usr/bin/env bash
# Session 57: this session's clause reader against session 56's, for the default transformer
# written53ab. Two changes: "as you do it" and "as you do that" end a clause as "as you do so"
# does (a filler, not the connective "as you"), and, in a text with no "and", a "but" between a
# clause that says a turn and one that says none, neither negated, joins two moves as a plain
# "and" does ("sidestep left but rotate to your right as you do it"), where both clauses say a
# direction (not "like a pirouette but slow", a training line of written57 read before any
# result, which this condition was added for). Only the lines whose
# reading changes are rerun (results/session56/reader.sh), merged into session 56's runs of
# written53ab (written53ab_w; dev57 and fresh57 run in this session with session 56's
# binaries, runs/bin56).
#
# The rule, set here before any of its results: it ships if the development sets (dev, dev2,
# dev3, dev4, dev52, dev53, dev57) together gain and none loses more than 0.5 points per line, and
# the twelve unseen sets of session 52 lose at most 0.5 points per line. The blind test sets
# (fresh52b, fresh53, fresh53c, fresh57) are reported either way and take no part in it.
# Usage: results/session57/reader.sh SET...   (output results/session57/generalization_SET_written53ab_57_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written53ab_w OUT=results/session57 results/session56/reader.sh written53ab_57 \
  assets/behavior/written53ab runs/bin56 "$@"
