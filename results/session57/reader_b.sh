#!/usr/bin/env bash
# Session 57: a second change to the reader, on top of results/session57/reader.sh's (which
# shipped): after a comma, a clause that tells what someone else does or wants is left out as a
# statement is ("please turn right in place, the gate agent wants to scan your badge", "three
# steps to the left, we need this lane clear", "swing round to the right, dave's calling you";
# not "i want you to turn left"): ilc_behavior::lexicon's tells_of_others. It was written from
# dev57's misreadings of written57 (a development set). Binaries: runs/bin57a (the first
# reader), runs/bin57b (this one, built in /work/t57 while an evaluation ran from target/).
#
# The rule, set here before any of its results: with written53ab, against the first reader
# (written53ab_57_w), it ships if the development sets (dev, dev2, dev3, dev4, dev52, dev53, dev57)
# together gain and none loses more than 0.5 points per line, and the twelve unseen sets of
# session 52 lose at most 0.5 points per line. The blind test sets (fresh52b, fresh53, fresh53c,
# fresh57) are reported either way and take no part in it.
# Usage: results/session57/reader_b.sh SET...   (output results/session57/generalization_SET_written53ab_57b_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written53ab_57_w OUT=results/session57 NEW=runs/bin57b results/session56/reader.sh \
  written53ab_57b assets/behavior/written53ab runs/bin57a "$@"
