#!/usr/bin/env bash
# Session 59: a second change to the reader, on top of results/session59/reader.sh's, written
# from dev59's misreadings (so dev59 is worn for it) and two of dev58 and dev52: after a comma,
# "those ..." and "these ..." say what others do (ilc_behavior::lexicon OTHER_SUBJECTS: "those
# spines will scratch your paint"), as does a name with "'s" before a noun and an auxiliary
# ("jamal's ball has rolled behind you"); "to get / let / make / avoid / keep / ..." after a
# command that says a direction or a stop is what the move is for ("sidestep right for two
# seconds to get clear of the skip lorry"); an interjection at the start with at most one word
# after it ("shh", "okay buddy") and a short statement about a named thing ("curtain's up")
# are dropped when they say no direction and no word of a primitive's phrasings
# (lexicon::is_leading_aside). Binaries: runs/bin59a (the first reader of this session),
# runs/bin59b (this one, built in /work/t58).
#
# The rule, set here before any of its results: with written57, against the first reader
# (written57_59a_w), it ships if the development sets (dev52, dev53, dev57, dev58, dev59)
# together gain and none loses more than 0.5 points per line, and the twelve unseen sets of
# session 52 lose at most 0.5 points per line. The blind test sets (fresh52b, fresh53, fresh53c,
# fresh57, fresh58, fresh59) are reported either way and take no part in it.
# Usage: results/session59/reader_b.sh SET...   (output results/session59/generalization_SET_written57_59b_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written57_59a_w OUT=results/session59 NEW=runs/bin59b results/session56/reader.sh \
  written57_59b assets/behavior/written57 runs/bin59a "$@"
