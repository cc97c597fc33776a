#!/usr/bin/env bash
# Session 51: how the clause reader (ilc_behavior::clauses, the default transformer's encoder)
# reads the paraphrase sets and the paraphrase generator's wordings, without physics
# (examples/read_clauses). Output: results/session51/readings_*.{json,txt}.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=results/session51
sets() { for s in "$@"; do
  if [ "$s" = dev ]; then echo "--commands assets/language/paraphrases.jsonl";
  else echo "--commands assets/language/paraphrases_$s.jsonl"; fi; done; }
target/release/examples/read_clauses $(sets dev dev2 dev3 dev4) --json $out/readings_dev.json | tee $out/readings_dev.txt
target/release/examples/read_clauses $(sets fresh51 fresh48 fresh46 fresh45 fresh44 fresh43 fresh42 heldout fresh34 fresh40 fresh41) \
  --json $out/readings_unseen.json | tee $out/readings_unseen.txt
# 300 grammar compositions (half sequences, half parallel; seeded) and all 104 single
# instructions, each said in the generator's wordings (4 and 6 each, the instruction itself left out).
python3 - <<'PY'
import random
random.seed(51)
trans = ["walk forward", "walk backward", "step left", "step right", "run forward"]
prims = ["stop"] + trans + ["turn left", "turn right"]
def part(p):
    if random.random() < 0.5:
        return p
    n = random.randint(1, 3)
    unit = random.choice(["second", "step"])
    return f"{p} for {n} {unit}{'s' if n > 1 else ''}"
out = set()
while len(out) < 300:
    if random.random() < 0.5:
        a, b = part(random.choice(prims)), part(random.choice(prims))
        if a.split(" for")[0] != b.split(" for")[0]:
            out.add(f"{a} then {b}")
    else:
        out.add(f"{part(random.choice(trans))} while {random.choice(['turning left', 'turning right'])}")
open("/tmp/session51_compositions.txt", "w").write("\n".join(sorted(out)) + "\n")
singles = list(prims)
for p in prims:
    for n in range(1, 7):
        singles += [f"{p} for {n} second{'s' if n > 1 else ''}", f"{p} for {n} step{'s' if n > 1 else ''}"]
open("/tmp/session51_singles.txt", "w").write("\n".join(singles) + "\n")
PY
drop_own() { python3 -c "
import json, sys
for line in sys.stdin:
    d = json.loads(line)
    if d['text'] != d['canonical']:
        print(json.dumps(d))"; }
target/release/examples/paraphrase --instructions /tmp/session51_compositions.txt --wordings 4 --seed 51 | drop_own > /tmp/session51_compositions.jsonl
target/release/examples/paraphrase --instructions /tmp/session51_singles.txt --wordings 6 --seed 51 | drop_own > /tmp/session51_singles.jsonl
target/release/examples/read_clauses --commands /tmp/session51_compositions.jsonl --json $out/readings_generator_compositions.json | tee $out/readings_generator_compositions.txt
target/release/examples/read_clauses --commands /tmp/session51_singles.jsonl --json $out/readings_generator_singles.json | tee $out/readings_generator_singles.txt
