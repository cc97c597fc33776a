#!/usr/bin/env bash
# Session 58: a second change to the reader, on top of results/session58/reader.sh's (which
# shipped), written from dev58's misreadings of written57 (so dev58 is worn for it):
#   - a negation "no" with an "-ing" word is left out ("just walk on ahead, and no running near
#     the horses", "step left, no turning");
#   - "before" with another subject starts a clause about something else ("three running steps
#     forward before the scene change"), not a sequence ("before that" and "before you walk on"
#     still are);
#   - "leg it" is said as "run".
# Binaries: runs/bin58a (the first reader), runs/bin58b (this one, built in /work/t58 while an
# evaluation ran from target/).
#
# The rule, set here before any of its results: with written57, against the first reader
# (written57_58a_w), it ships if the development sets (dev, dev2, dev3, dev4, dev52, dev53,
# dev57, dev58) together gain and none loses more than 0.5 points per line, and the twelve unseen
# sets of session 52 lose at most 0.5 points per line. The blind test sets (fresh52b, fresh53,
# fresh53c, fresh57, fresh58) are reported either way and take no part in it.
# Usage: results/session58/reader_b.sh SET...   (output results/session58/generalization_SET_written57_58b_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written57_58a_w OUT=results/session58 NEW=runs/bin58b results/session56/reader.sh \
  written57_58b assets/behavior/written57 runs/bin58a "$@"
