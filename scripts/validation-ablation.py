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

Writes the table (Markdown) to stdout, with --csv the per-seed rows and
with --json the table's rows (the study's results.json, one key a table).
--from-csv rebuilds the table from such a CSV instead of the runs:

    python3 scripts/validation-ablation.py --from-csv results/validation/data/ablation-dqn.csv \
        --trace results/validation/data/trace-dqn-0.csv ... --json results/validation/results.json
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


def from_csv(path: Path) -> list[tuple[str, dict[int, dict]]]:
    """The schedules' per-seed rows of a CSV this script wrote (--csv)."""
    rows: dict[str, dict[int, dict]] = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["schedule"], {})[int(r["seed"])] = {
                "score": float(r["score"]), "success": float(r["success"]),
                "selected": int(r["selected_episode"]), "checks": int(r["checks"]), "raced": int(r["raced"]),
                "val_steps": int(r["validation_steps"]) if r["validation_steps"] else None,
                "train_steps": int(r["training_steps"]) if r["training_steps"] else None,
            }
    return list(rows.items())


def summarize(label: str, per_seed: dict[int, dict], base: dict[int, dict], traces: list[str]) -> dict:
    """One schedule's row of the table: means with intervals across seeds,
    agreement with today's selection, checks raced out and validation cost
    (its own steps, else today's full-check traces, else None)."""
    seeds = sorted(base)
    score = bootstrap([per_seed[s]["score"] for s in seeds])
    success = bootstrap([per_seed[s]["success"] for s in seeds])
    row = {
        "schedule": label, "seeds": len(seeds),
        "score": score[0], "score_low": score[1], "score_high": score[2],
        "success": success[0], "success_low": success[1], "success_high": success[2],
        "selects_today": sum(per_seed[s]["selected"] == base[s]["selected"] for s in seeds),
        "raced": sum(per_seed[s]["raced"] for s in seeds),
        "checks": sum(per_seed[s]["checks"] for s in seeds),
        "validation_cost": None, "cost_from_traces": None,
    }
    if all(per_seed[s]["val_steps"] is not None for s in seeds):
        row["validation_cost"] = sum(per_seed[s]["val_steps"] for s in seeds) / sum(
            per_seed[s]["train_steps"] for s in seeds)
    elif traces:
        val, train, n = trace_cost(traces)
        row["validation_cost"], row["cost_from_traces"] = val / train, n
    return row


def markdown(rows: list[dict]) -> str:
    lines = [
        "| schedule | seeds | held-out score (95% CI) | success (95% CI) | selects today's check | checks raced out | validation env steps / training env steps |",
        "| --- | ---: | --- | --- | ---: | ---: | ---: |",
    ]
    for r in rows:
        cost = "not recorded" if r["validation_cost"] is None else f"{r['validation_cost']:.3f}"
        if r["cost_from_traces"]:
            cost += f" (full-check traces of {r['cost_from_traces']} seeds)"
        lines.append(
            f"| {r['schedule']} | {r['seeds']} | {r['score']:.1f} ({r['score_low']:.1f} to {r['score_high']:.1f}) | "
            f"{r['success']:.3f} ({r['success_low']:.3f} to {r['success_high']:.3f}) | "
            f"{r['selects_today']}/{r['seeds']} | {r['raced']}/{r['checks']} | {cost} |"
        )
    return "\n".join(lines)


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
    parser.add_argument("--from-csv", type=Path, help="read every schedule's per-seed rows from a CSV --csv wrote")
    parser.add_argument("--json", type=Path, help="write the table's rows here as JSON (a study's results.json)")
    parser.add_argument("--json-key", default="dqn", help="the key of this table in --json (the file is updated)")
    args = parser.parse_args()
    if args.from_csv:
        rows = from_csv(args.from_csv)
    else:
        rows = [(args.today_label, today(args.today, args.experiment))]
        for item in args.run:
            label, folder = item.split("=", 1)
            rows.append((label, run(Path(folder))))
    base = rows[0][1]
    seeds = sorted(base)
    for label, per_seed in rows[1:]:
        if sorted(per_seed) != seeds:
            sys.exit(f"{label}: seeds {sorted(per_seed)}, today's are {seeds}")
    table = [summarize(label, per_seed, base, args.trace) for label, per_seed in rows]
    print(markdown(table))
    if args.json:
        results = json.loads(args.json.read_text()) if args.json.exists() else {}
        results[args.json_key] = {r["schedule"]: r for r in table}
        tmp = args.json.with_name(args.json.name + ".tmp")
        tmp.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
        tmp.replace(args.json)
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
