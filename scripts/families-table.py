#!/usr/bin/env python3
"""Markdown table of `heatplan eval --json` reports side by side: one row per setting,
success % / worst-episode % per report. Usage: families-table.py NAME=report.json ..."""
import json
import sys

cols = []
for arg in sys.argv[1:]:
    name, path = arg.split("=", 1)
    rep = json.load(open(path))
    cols.append((name, {s["setting"]: s for s in rep["settings"]}))
rows = []
for _, settings in cols:
    for s in settings:
        if s not in rows:
            rows.append(s)
print("| setting | " + " | ".join(f"{n} success / worst" for n, _ in cols) + " |")
print("|---|" + "---|" * len(cols))
for r in rows:
    cells = []
    for _, settings in cols:
        s = settings.get(r)
        cells.append("" if s is None else f"{100 * s['success_rate']:.2f} / {100 * s['min_success_rate']:.0f}")
    print(f"| {r} | " + " | ".join(cells) + " |")
