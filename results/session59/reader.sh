#!/usr/bin/env bash
# Session 59: a reading form that is an instruction of the grammar drives the transformer in
# the grammar's canonical wording (ilc::stack::LoadedStack::read, ilc_behavior::paraphrase::
# Shape::of reading any spelling the parser accepts), written from dev57's "Side-step right
# while turning left, we're filming ..." (1 % of its ticks right: the parser reads the hyphened
# "side-step" as "side step", the transformer does not). Binaries: runs/bin58d (session 58's
# reader, the default), runs/bin59a (this one, built in /work/t58).
#
# The rule, set here before any of its results: with written57, against session 58's reader
# (written57_58d_w), it ships if the development sets (dev52, dev53, dev57, dev58, dev59; the
# older dev, dev2, dev3 and dev4 have no run with written57) together gain and none loses more
# than 0.5 points per line, and the twelve unseen sets of session 52 lose at most 0.5 points per
# line. The blind test sets
# (fresh52b, fresh53, fresh53c, fresh57, fresh58, fresh59) are reported either way and take no
# part in it.
# Usage: results/session59/reader.sh SET...   (output results/session59/generalization_SET_written57_59a_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written57_58d_w OUT=results/session59 NEW=runs/bin59a results/session56/reader.sh \
  written57_59a assets/behavior/written57 runs/bin58d "$@"
