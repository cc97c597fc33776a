#!/usr/bin/env bash
# Session 56: the clause reader of this session against session 53's, with written52
# (results/session56/reader.sh's runs, written52_w, against written52_r), every set.
set -euo pipefail
cd "$(dirname "$0")/../.."
python3 results/session53/compare.py written52_r written52_w
