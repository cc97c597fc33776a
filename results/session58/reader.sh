#!/usr/bin/env bash
# Session 58: a change to the reader (ilc_behavior::lexicon, without_context and tells_of_others),
# written from dev57's misreadings (a development set, worn) before dev58 was read by any model:
#   - a manner said after a command and ", so" is left out, not read as the command ("turn left
#     for two seconds, the red light's on, so do it gently", "walk backwards while turning right,
#     ..., so curve around it", "run ahead, ..., so to speak"; not "too far to the left, so stop");
#   - the "so" a leading statement leaves is dropped ("there's a puddle in front of you, so
#     reverse" as "reverse");
#   - after a comma, a clause that starts with "which", "that" and a verb ("that puts you facing
#     the desk") or "that" with a noun and an auxiliary ("that blade doesn't care"), or with
#     "we've", "we'll", "i've", "i'll", "they've", "they'll" is left out ("we've got ninety
#     seconds to make the connection", "i'll follow you").
# Binaries: runs/bin57b (session 57's reader), runs/bin58a (this one, built in /work/t58).
#
# The rule, set here before any of its results: with written57 (the default), against session
# 57's reader (written57_w), it ships if dev58 (not read by any model when the change was
# written) loses nothing, the development sets (dev, dev2, dev3, dev4, dev52, dev53, dev57, dev58)
# together gain and none loses more than 0.5 points per line, and the twelve unseen sets of
# session 52 lose at most 0.5 points per line. The blind test sets (fresh52b, fresh53, fresh53c,
# fresh57, fresh58) are reported either way and take no part in it.
# Usage: results/session58/reader.sh SET...   (output results/session58/generalization_SET_written57_58a_w.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
BASE=written57_w OUT=results/session58 NEW=runs/bin58a results/session56/reader.sh \
  written57_58a assets/behavior/written57 runs/bin57b "$@"
