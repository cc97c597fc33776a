#!/usr/bin/env bash
# Session 59: a third change to the reader, on top of results/session59/reader_b.sh's, written
# from dev59b's misreadings (so dev59b is worn for it): after "and" a statement or what will
# follow ("and you're at the mackerel", "and you'll be at the tray"), and after "and" or
# "before you" a clause at the end that says no motion (ilc_behavior::clauses::says_motion: "and
# prove him wrong", "before you melt your feet") are left out; after a comma, a statement after
# "now", "your sensor's pointed ...", and a simile after a direction ("like a bourree") too
# (ilc_behavior::lexicon); an "and" whose second clause says to stand still is a sequence ("walk
# six steps forward and stop"), an "and" where one clause says a turn and the other not is read
# as a translation and a turn ("walk forward and arc gently to your left"), an "and" with a
# clause read as a turn that says no direction is no composition, and a bare count in a second
# clause takes the first's unit ("three seconds turning left, then walk forward for two")
# (ilc_behavior::clauses). Binaries: runs/bin59b (the second reader of this session),
# runs/bin59c (this one, built in /work/t58).
#
# The rule, set here before any of its results: with written57, against the second reader
# (written57_59b_w), it ships if the development sets (dev52, dev53, dev57, dev58, dev59,
# dev59b) together gain and none loses more than 0.5 points per line, and the twelve unseen sets
# of session 52 lose at most 0.5 points per line. The blind test sets (fresh52b, fresh53,
# fresh53c, fresh57, fresh58, fresh59) are reported either way and take no part in it.
# Usage: results/session59/reader_c.sh SET...   (output results/session59/generalization_SET_written57_59c_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written57_59b_w OUT=results/session59 NEW=runs/bin59c results/session56/reader.sh \
  written57_59c assets/behavior/written57 runs/bin59b "$@"
