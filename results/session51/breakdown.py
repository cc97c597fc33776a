#!/usr/bin/env python3
"""Session 51: the figures of the README's Session 51 section that come from results already on
disk. (1) The eleven unseen sets' parallel, mixed-direction and sequential compositions, whole
sentences (ensemble45) against clause by clause (clauses.sh's JSON), and that every line not read
clause by clause scores the same. (2) The clause reader's nearest-wording reading of the
development sets' single commands (readings.sh's readings_dev.json) against the transformer's
closed-loop accuracy on them (session 45's runs of the same weights).

Usage: results/session51/breakdown.py   (from the repository root)
"""
import json

UNSEEN = ["fresh51", "fresh48", "fresh46", "fresh45", "fresh44", "fresh43", "fresh42",
          "heldout", "fresh34", "fresh40", "fresh41"]
DEV = ["dev", "dev2", "dev3", "dev4"]
OVERRIDES = {s: f"results/session45/generalization_{s}_soup44.json" for s in ["fresh45"] + DEV}
OVERRIDES["fresh46"] = "results/session46/generalization_fresh46_ensemble45.json"
OVERRIDES["fresh48"] = "results/session48/generalization_fresh48_ensemble45.json"
OVERRIDES["fresh51"] = "results/session51/generalization_fresh51_ensemble45.json"
MIXED = {"step left while turning right", "step right while turning left"}


def whole(s):
    return json.load(open(OVERRIDES.get(s, f"results/session44/generalization_{s}_soup44.json")))


def clauses(s):
    return json.load(open(f"results/session51/generalization_{s}_clauses51.json"))


def mean(v):
    return 100 * sum(v) / len(v)


groups = {"parallel": ([], []), "mixed-direction": ([], []), "sequence": ([], [])}
unread, unread_changed = 0, 0
for s in UNSEEN + DEV:
    for b, c in zip(whole(s)["lines"], clauses(s)["lines"]):
        assert b["text"] == c["text"]
        if not c.get("read_as"):
            unread += 1
            unread_changed += b["accuracy"] != c["accuracy"]
        if s not in UNSEEN or b["category"] != "Composition":
            continue
        kinds = ["parallel"] if " while " in b["canonical"] else ["sequence"]
        if b["canonical"] in MIXED:
            kinds.append("mixed-direction")
        for kind in kinds:
            groups[kind][0].append(b["accuracy"])
            groups[kind][1].append(c["accuracy"])
for kind, (b, c) in groups.items():
    print(f"unseen {kind} compositions ({len(b)} lines): {mean(b):.2f} -> {mean(c):.2f} %")
print(f"lines not read clause by clause (all fifteen sets): {unread}, {unread_changed} changed")

accuracy = {l["text"]: l["accuracy"] for s in DEV for l in whole(s)["lines"]}
singles = [l for l in json.load(open("results/session51/readings_dev.json"))["lines"]
           if l["category"] != "Composition"]
right = sum(l["nearest_single"] == l["canonical"] for l in singles)
print(f"development single commands: nearest wording right on {right} of {len(singles)}; "
      f"the transformer {mean([accuracy[l['text']] for l in singles]):.1f} % per tick")
