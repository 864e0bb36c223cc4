#!/usr/bin/env python3
"""What racing does to the report's validation-curve numbers: per seed, the
"env steps to 200" (the first check scoring 200 or more) and the "area"
(mean validation score over the budget, the latest check at each 10,000
steps, as lunarlab-paper's ours.rs and scripts/guide-report.py compute
them), for today's full checks (a reproduce report's data) and a raced run
folder, where a raced-out check enters with the mean of the episodes it
played.

    python3 scripts/validation-curves.py results/full/data lunarlab-dqn runs/validation/race
    python3 scripts/validation-curves.py results/full/data lunarlab-dqn \
        results/validation/data/candidate-checks.csv race
"""

from __future__ import annotations

import csv
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path

GRID, BUDGET = 10_000, 500_000


def area(rows: list[tuple[int, float]]) -> float:
    out = []
    for g in range(GRID, BUDGET + 1, GRID):
        seen = [v for s, v in rows if s <= g]
        out.append(seen[-1] if seen else rows[0][1])
    return statistics.fmean(out)


def to200(rows: list[tuple[int, float]]) -> int:
    return min(next((s for s, v in rows if v >= 200.0), BUDGET), BUDGET)


def main() -> int:
    data, experiment, folder = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
    raced_checks: dict[int, list[tuple[int, float]]] = defaultdict(list)
    if folder.is_file():
        with open(folder, newline="") as f:
            for r in csv.DictReader(f):
                if r["run"] == sys.argv[4]:
                    raced_checks[int(r["seed"])].append((int(r["env_steps"]), float(r["score"])))
    else:
        for seed_dir in folder.glob("seed-*"):
            lines = (seed_dir / "validation.jsonl").read_text().splitlines()
            raced_checks[int(seed_dir.name[5:])] = [
                (c["env_steps"], c["score"]) for c in map(json.loads, lines)
            ]
    today: dict[int, list[tuple[int, float]]] = defaultdict(list)
    with open(data / "validation-checks.csv", newline="") as f:
        for r in csv.DictReader(f):
            if r["experiment"] == experiment:
                today[int(r["seed"])].append((int(r["env_steps"]), float(r["score"])))
    print("| seed | steps to 200, full | raced | area, full | raced |")
    print("| ---: | ---: | ---: | ---: | ---: |")
    diffs = []
    for seed in sorted(today):
        raced = raced_checks[seed]
        a, b = area(today[seed]), area(raced)
        diffs.append(b - a)
        print(f"| {seed} | {to200(today[seed])} | {to200(raced)} | {a:.1f} | {b:.1f} |")
    print(f"\nmean area change (raced - full): {statistics.fmean(diffs):+.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
