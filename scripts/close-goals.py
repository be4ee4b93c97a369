#!/usr/bin/env python3
"""How much of each family's misses comes from goals too close to tell apart.

The narrowest heat level has a std of 5 px on the paper's map, so two goals 10-14 px apart
(the families keep at least `generate::GOAL_SEPARATION` = 10 px) make one merged peak, and the
particles settle between them, outside both 5 px success radii. This splits each family's
episodes at a goal distance and prints a markdown table: all episodes, then only those whose
goals are at least that far apart, for each field.

    heatplan eval --field exact --robust --on-collision reject --families --settings uni \\
        --export-episodes EPS > /dev/null
    heatplan eval EPS/*.json --field exact   --robust --on-collision reject --json > exact.json
    heatplan eval EPS/*.json --field learned --robust --on-collision reject --json > learned.json
    scripts/close-goals.py EPS 14 exact=exact.json learned=learned.json
"""
import json
import math
import sys
from collections import defaultdict

eps_dir, apart = sys.argv[1], float(sys.argv[2])
reports = [(a.split("=", 1)[0], json.load(open(a.split("=", 1)[1]))) for a in sys.argv[3:]]


def nearest_goals(name):
    goals = json.load(open(f"{eps_dir}/{name}.json"))["goals"]
    return min((math.dist(a, b) for i, a in enumerate(goals) for b in goals[i + 1:]), default=math.inf)


near = {}
rates = defaultdict(dict)  # family -> field -> [(rate, nearest)]
for field, rep in reports:
    for s in rep["scenarios"]:
        if s["success_rate"] is None:
            continue
        if s["name"] not in near:
            near[s["name"]] = nearest_goals(s["name"])
        rates[s["name"].rsplit("-", 1)[0]].setdefault(field, []).append((s["success_rate"], near[s["name"]]))


def cell(xs):
    return f"{100 * sum(xs) / len(xs):.2f} / {100 * min(xs):.0f}" if xs else ""


names = [f for f, _ in reports]
print(f"| family | episodes (goals {apart:g} px or more apart) | "
      + " | ".join(f"{n}: all | {n}: goals apart" for n in names) + " |")
print("|---|---|" + "---|---|" * len(names))
for fam in sorted(rates):
    cols = rates[fam]
    first = cols[names[0]]
    kept = sum(1 for _, d in first if d >= apart)
    cells = []
    for n in names:
        xs = cols.get(n, [])
        cells += [cell([r for r, _ in xs]), cell([r for r, d in xs if d >= apart])]
    print(f"| {fam} | {len(first)} ({kept}) | " + " | ".join(cells) + " |")
