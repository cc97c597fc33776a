#!/usr/bin/env bash
# Session 59: a fourth change to the reader, on top of results/session59/reader_c.sh's, from
# dev3's "stop walking" (8 % of its ticks right with the third reader: the transformer's
# whole-sentence reading walks on): "stop" with a motion's "-ing" word ("stop walking", "stop
# moving", "stop running", "stop turning", ...) is said as "stop" (ilc_behavior::lexicon
# TAUGHT_WORDS). Binaries: runs/bin59c (the third reader), runs/bin59d (this one, built in
# /work/t58).
#
# The rule, set here before any of its results: with written57, against the third reader
# (written57_59c_w), it ships if the development sets (dev, dev2, dev3, dev4, dev52, dev53,
# dev57, dev58, dev59, dev59b) together gain and none loses more than 0.5 points per line, and
# the twelve unseen sets of session 52 lose at most 0.5 points per line. The blind test sets
# (fresh52b, fresh53, fresh53c, fresh57, fresh58, fresh59) are reported either way and take no
# part in it.
# Usage: results/session59/reader_d.sh SET...   (output results/session59/generalization_SET_written57_59d_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written57_59c_w OUT=results/session59 NEW=runs/bin59d results/session56/reader.sh \
  written57_59d assets/behavior/written57 runs/bin59c "$@"
