#!/usr/bin/env python3
"""The validation ablation's table: today's schedule (full greedy checks of
20 episodes every 30 training episodes) against racing schedules, on the
same training seeds of plain DQN under lunarlab's protocol.

Today's schedule is read from a reproduce report's data (default
`results/full/data`, experiment `lunarlab-dqn`), each candidate from a run
folder `lunarlab train` wrote. For each: the held-out score and success of
the selected weights (100 test episodes per seed; mean across seeds with a
95% percentile-bootstrap interval), how often its selected check is
today's, and what validation cost: the env steps its checks played as a
share of the training env steps (machine-independent; today's from the
full traces of `validation_trace` when given, as the report's data does
not record it), and the checks raced out.

    python3 scripts/validation-ablation.py --today results/full/data \\
        --run "race, every 30=runs/valid-race" --run "race, every 60=runs/valid-race60" \\
        --trace results/validation/data/trace-dqn-100.csv ...

Writes the table (Markdown) to stdout, and with --csv the per-seed rows.
"""

from __future__ import annotations

import argparse
import csv
import json
import random
import statistics
import sys
from collections import defaultdict
from pathlib import Path

RESAMPLES = 10_000


def bootstrap(values: list[float]) -> tuple[float, float, float]:
    """Mean and 95% percentile-bootstrap interval (fixed seed)."""
    rng = random.Random(0)
    means = sorted(
        statistics.fmean(rng.choices(values, k=len(values))) for _ in range(RESAMPLES)
    )
    return statistics.fmean(values), means[int(0.025 * RESAMPLES)], means[int(0.975 * RESAMPLES) - 1]


def best(checks: list[dict]) -> dict:
    """The first full check of the highest score (lunarlab_train::best_check)."""
    out = None
    for c in checks:
        if c.get("played") in (None, ""):
            if out is None or float(c["score"]) > float(out["score"]):
                out = c
    return out


def today(data: Path, experiment: str) -> dict[int, dict]:
    checks: dict[int, list[dict]] = defaultdict(list)
    with open(data / "validation-checks.csv", newline="") as f:
        for r in csv.DictReader(f):
            if r["experiment"] == experiment:
                checks[int(r["seed"])].append(r)
    test: dict[int, list[dict]] = defaultdict(list)
    with open(data / "evaluation-episodes.csv", newline="") as f:
        for r in csv.DictReader(f):
            if r["agent"] == experiment and float(r["epsilon"]) == 0.0:
                test[int(r["seed"])].append(r)
    return {
        seed: {
            "score": statistics.fmean(float(e["score"]) for e in test[seed]),
            "success": statistics.fmean(float(e["success"]) for e in test[seed]),
            "selected": int(best(checks[seed])["episode"]),
            "checks": len(checks[seed]),
            "raced": 0,
            "val_steps": None,
            "train_steps": None,
        }
        for seed in sorted(test)
    }


def run(folder: Path) -> dict[int, dict]:
    out = {}
    for seed_dir in sorted(folder.glob("seed-*"), key=lambda p: int(p.name[5:])):
        result_path = seed_dir / "result.json"
        if not result_path.exists():
            continue
        result = json.loads(result_path.read_text())
        checks = [json.loads(l) for l in (seed_dir / "validation.jsonl").read_text().splitlines() if l.strip()]
        episodes = result["evaluation"]["episodes"]
        out[result["seed"]] = {
            "score": statistics.fmean(e["score"] for e in episodes),
            "success": statistics.fmean(float(e["score"] > 200.0) for e in episodes),
            "selected": result["selected"]["episode"],
            "checks": len(checks),
            "raced": sum(c.get("played") is not None for c in checks),
            "val_steps": sum(c["steps"] for c in checks) if all(c.get("steps") is not None for c in checks) else None,
            "train_steps": result["env_steps"],
        }
    return out


def trace_cost(paths: list[str]) -> tuple[int, int, int]:
    """(validation steps, training steps, seeds) of full-check traces: the
    report's data does not record what a check played."""
    val, train = 0, defaultdict(int)
    for path in paths:
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                val += int(r["length"])
                key = int(r["seed"])
                train[key] = max(train[key], int(r["env_steps"]))
    return val, sum(train.values()), len(train)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--today", type=Path, default=Path("results/full/data"))
    parser.add_argument("--experiment", default="lunarlab-dqn")
    parser.add_argument(
        "--today-label", default="today: full checks of 20, every 30", help="the first row's name"
    )
    parser.add_argument("--run", action="append", default=[], help="LABEL=FOLDER of a candidate")
    parser.add_argument("--trace", action="append", default=[], help="a full-check trace, for today's cost")
    parser.add_argument("--csv", type=Path, help="write per-seed rows here")
    args = parser.parse_args()
    rows = [(args.today_label, today(args.today, args.experiment))]
    for item in args.run:
        label, folder = item.split("=", 1)
        rows.append((label, run(Path(folder))))
    base = rows[0][1]
    seeds = sorted(base)
    for label, per_seed in rows[1:]:
        if sorted(per_seed) != seeds:
            sys.exit(f"{label}: seeds {sorted(per_seed)}, today's are {seeds}")
    print("| schedule | seeds | held-out score (95% CI) | success (95% CI) | selects today's check | checks raced out | validation env steps / training env steps |")
    print("| --- | ---: | --- | --- | ---: | ---: | ---: |")
    for label, per_seed in rows:
        score = bootstrap([per_seed[s]["score"] for s in seeds])
        success = bootstrap([per_seed[s]["success"] for s in seeds])
        same = sum(per_seed[s]["selected"] == base[s]["selected"] for s in seeds)
        raced = sum(per_seed[s]["raced"] for s in seeds)
        checks = sum(per_seed[s]["checks"] for s in seeds)
        if all(per_seed[s]["val_steps"] is not None for s in seeds):
            cost = sum(per_seed[s]["val_steps"] for s in seeds) / sum(per_seed[s]["train_steps"] for s in seeds)
            cost_text = f"{cost:.3f}"
        elif args.trace:
            val, train, n = trace_cost(args.trace)
            cost_text = f"{val / train:.3f} (full-check traces of {n} seeds)"
        else:
            cost_text = "not recorded"
        print(
            f"| {label} | {len(seeds)} | {score[0]:.1f} ({score[1]:.1f} to {score[2]:.1f}) | "
            f"{success[0]:.3f} ({success[1]:.3f} to {success[2]:.3f}) | {same}/{len(seeds)} | "
            f"{raced}/{checks} | {cost_text} |"
        )
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["schedule", "seed", "score", "success", "selected_episode", "checks", "raced", "validation_steps", "training_steps"])
            for label, per_seed in rows:
                for s in seeds:
                    r = per_seed[s]
                    w.writerow([label, s, r["score"], r["success"], r["selected"], r["checks"], r["raced"], r["val_steps"] or "", r["train_steps"] or ""])
    return 0


if __name__ == "__main__":
    sys.exit(main())
