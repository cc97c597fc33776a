#!/usr/bin/env bash
# Session 58: a fourth change to the reader, on top of results/session58/reader_c.sh's (which
# shipped), written from dev58's misreadings (so dev58 is worn for it): a clause of a composition
# that says forward ("forward", "forwards", "ahead") and nothing that says back ("backward",
# "reverse", "backing", "retreat", ..., or "back" with no determiner before it: "the back of the
# set" is a place) is not read as a walk backward ("walk forward round the back of the set"):
# ilc_behavior::clauses::WordCues's forward cue. Binaries: runs/bin58c (the third reader),
# runs/bin58d (this one, built in /work/t58).
#
# The rule, set here before any of its results: with written57, against the third reader
# (written57_58c_w), it ships if the development sets (dev, dev2, dev3, dev4, dev52, dev53,
# dev57, dev58) together gain and none loses more than 0.5 points per line, and the twelve
# unseen sets of session 52 lose at most 0.5 points per line. The blind test sets (fresh52b,
# fresh53, fresh53c, fresh57, fresh58) are reported either way and take no part in it.
# Usage: results/session58/reader_d.sh SET...   (output results/session58/generalization_SET_written57_58d_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written57_58c_w OUT=results/session58 NEW=runs/bin58d results/session56/reader.sh \
  written57_58d assets/behavior/written57 runs/bin58c "$@"
