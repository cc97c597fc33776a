#!/usr/bin/env bash
# Session 58: a third change to the reader, on top of results/session58/reader_b.sh's (which
# shipped), written from written58's misreading of a dev58 line (so dev58 is worn for it): after
# a comma, a clause that tells what will come of the command or of not doing it is left out
# ("swing round to the right as you reverse, you'll clear the coat rack"; "you'll need to ...",
# "you'll have to ..." and "you'll want to ..." are kept): ilc_behavior::lexicon's
# tells_what_follows. Binaries: runs/bin58b (the second reader), runs/bin58c (this one, built in
# /work/t58 while an evaluation ran from target/).
#
# The rule, set here before any of its results: with written57, against the second reader
# (written57_58b_w), it ships if the development sets (dev, dev2, dev3, dev4, dev52, dev53,
# dev57, dev58) together lose nothing and none loses more than 0.5 points per line, and the
# twelve unseen sets of session 52 lose at most 0.5 points per line. The blind test sets
# (fresh52b, fresh53, fresh53c, fresh57, fresh58) are reported either way and take no part in it.
# Usage: results/session58/reader_c.sh SET...   (output results/session58/generalization_SET_written57_58c_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written57_58b_w OUT=results/session58 NEW=runs/bin58c results/session56/reader.sh \
  written57_58c assets/behavior/written57 runs/bin58b "$@"
