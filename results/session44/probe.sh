#!/usr/bin/env bash
# Session 44: the command a behavior folder gives for each line of a demo script (one
# instruction a second: `<seconds> <instruction>`), read from the demo's timeline at the 6th
# tick after the line and at its last tick (x m/s, y m/s, turn rad/s).
# Usage: results/session44/probe.sh BEHAVIOR SCRIPT   (e.g. results/session44/mixed_parallels.txt)
set -euo pipefail
cd "$(dirname "$0")/../.."
behavior=$1; script=$2; out=$(mktemp -d)
target/release/examples/demo --behavior "$behavior" --script "$script" --seconds "$(wc -l < "$script")" \
  --no-gate --no-record --threads 1 --out "$out" > /dev/null
python3 - "$script" "$out/timeline.json" <<'PY'
import collections, json, sys
lines = open(sys.argv[1]).read().splitlines()
commands = collections.defaultdict(list)
for tick in json.load(open(sys.argv[2]))["ticks"]:
    commands[tick["instruction"]].append(tick["command"])
for index, sent in sorted(commands.items()):
    print(f"{sent[5]!s:22s} {sent[-1]!s:22s} {lines[index]}")
PY
rm -r "$out"
