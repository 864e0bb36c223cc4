#!/usr/bin/env python3
"""Tables, verdicts and the figure of the guidance study (issue 20).

    python3 scripts/guide-report.py sweep runs/strong-sweep   # validation only
    python3 scripts/guide-report.py bias value-bias.csv [--png OUT.png]  # the value_bias example's CSV
    python3 scripts/guide-report.py efficient runs/efficient [--md OUT.md] [--png OUT.png] [--json OUT.json]
        # "Learning to land in few steps": checks every 2,500 env steps
    python3 scripts/guide-report.py fade runs/fade [--md OUT.md] [--png OUT.png] [--json OUT.json]
        # the fall when the demonstrations fade: each row's across-seed mean
        # of the latest full check, on a 2,500-step grid (--all-checks:
        # raced checks too; --window N: the table's windows, default 25,000
        # env steps; scripts/continuous-guide-sweep.sh's runs use 5,000)
    python3 scripts/guide-report.py study runs/guide [--md OUT.md] [--png OUT.png] \
        [--from-report results/full/data lunarlab-dqn=dqn ...]

Reads the run folders `lunarlab train` wrote (seed-N/validation.csv and
seed-N/result.json), and with --from-report rows of a `reproduce` report's
data (validation-checks.csv, evaluation-episodes.csv: the same runs, kept as
tables); writes nothing into them. Intervals are 95% percentile
bootstraps across training seeds (10,000 resamples, fixed seed, so the same
folders give the same page). `sweep` looks at validation episodes only, as
choosing constants must; `study` adds the held-out test episodes.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import random
import statistics
import sys
from pathlib import Path

BUDGET = 500_000
GRID = 10_000
RESAMPLES = 10_000


def checks(seed_dir: Path) -> list[tuple[int, float]]:
    """(env_steps, validation score) of every greedy check, in order."""
    with open(seed_dir / "validation.csv", newline="") as f:
        return [(int(r["env_steps"]), float(r["score"])) for r in csv.DictReader(f)]


def emit(lines: list[str], md: Path | None, out_json: Path | None = None,
         data: dict | None = None) -> None:
    """Prints the table's lines, and writes them to `md` and `data` to
    `out_json` when given."""
    text = "\n".join(lines)
    print(text)
    if md:
        md.write_text(text + "\n")
    if out_json:
        out_json.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


def pyplot():
    """matplotlib's pyplot on the Agg backend, or None (and a note) if
    matplotlib is not installed."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure", file=sys.stderr)
        return None
    return plt


def save_figure(fig, png: Path) -> None:
    fig.savefig(png, dpi=110)
    print(f"wrote {png}", file=sys.stderr)


def full_checks(seed_dir: Path) -> list[tuple[int, float]]:
    """(env_steps, score) of the full checks only: a raced check (`played`
    below the check's episodes) is left out, since its score is the mean of
    the few episodes it played."""
    with open(seed_dir / "validation.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return [(int(r["env_steps"]), float(r["score"])) for r in rows if not r.get("played")]


def latest_on_grid(rows: list[tuple[int, float]], budget: int, grid: int) -> list[float]:
    """The latest check's score at each grid point (NaN before the first)."""
    out = []
    for g in range(grid, budget + 1, grid):
        seen = [v for s, v in rows if s <= g]
        out.append(seen[-1] if seen else math.nan)
    return out


def fall(means: list[float], grid: int) -> dict:
    """Where the across-seed mean curve first reaches 200, and its lowest
    point after that (the "no fall" goal: never below 170)."""
    first = next((i for i, m in enumerate(means) if m >= 200.0), None)
    if first is None:
        return {"reaches_200_at": None, "lowest_after": None, "lowest_at": None}
    low = min(range(first, len(means)), key=lambda i: means[i])
    return {"reaches_200_at": grid * (first + 1), "lowest_after": means[low],
            "lowest_at": grid * (low + 1)}


def window_means(rows: list[tuple[int, float]], budget: int, width: int) -> list[float]:
    """The mean full-check score in each window of `width` env steps (NaN
    in a window without a check)."""
    out = []
    for a in range(0, budget, width):
        inside = [v for s, v in rows if a < s <= a + width]
        out.append(statistics.fmean(inside) if inside else math.nan)
    return out


def fade(root: Path, md: Path | None, png: Path | None, out_json: Path | None,
         all_checks: bool = False, grid: int = 2_500, width: int = 25_000) -> None:
    """Each row's mean full-check score per window of `width` env steps
    (a seed's mean in the window, then the mean across seeds with its
    interval), its across-seed mean of the latest full check on a grid
    (the "no fall" goal's curve: where it first reaches 200 and its lowest
    point after that), and the figure."""
    runs = [p for p in sorted(root.iterdir()) if (p / "run.toml").exists() and seed_dirs(p)]
    if not runs:
        sys.exit(f"guide-report.py fade: no run folders with seed-N/validation.csv in {root}")
    budget = max(budget_of(r) for r in runs)
    heads = [f"{a // 1000}k-{(a + width) // 1000}k" for a in range(0, budget, width)]
    lines = [
        "| row | seeds | " + " | ".join(heads) + " | grid mean first 200 | lowest after (at) |",
        "| --- | --- | " + " | ".join("---" for _ in heads) + " | --- | --- |",
    ]
    data = {}
    for run in runs:
        dirs = seed_dirs(run)
        full = [(checks if all_checks else full_checks)(d) for d in dirs]
        per_seed = [latest_on_grid(f, budget, grid) for f in full]
        means = [statistics.fmean(c) if not any(math.isnan(v) for v in c) else math.nan
                 for c in zip(*per_seed)]
        f = fall([m if not math.isnan(m) else -math.inf for m in means], grid)
        windows = []
        for col in zip(*(window_means(r, budget, width) for r in full)):
            vals = [v for v in col if not math.isnan(v)]
            windows.append(bootstrap(vals) if len(vals) == len(col) else None)
        cells = [fmt(w) if w else "-" for w in windows]
        at = "never" if f["reaches_200_at"] is None else f"{f['reaches_200_at'] / 1000:g}k"
        low = "-" if f["lowest_after"] is None else f"{f['lowest_after']:.1f} ({f['lowest_at'] / 1000:g}k)"
        lines.append(f"| {run.name} | {len(dirs)} | " + " | ".join(cells) + f" | {at} | {low} |")
        grid_mean = [None if math.isnan(m) else m for m in means]  # JSON has no NaN
        data[run.name] = {"seeds": len(dirs), "budget": budget, "grid": grid, "grid_mean": grid_mean, **f,
                          "window": width, "windows": [list(w) if w else None for w in windows]}
    emit(lines, md, out_json, data)
    if png:
        draw_windows(data, png)


def draw_windows(data: dict[str, dict], png: Path) -> None:
    """Each row's mean full-check score per window, with its 95% interval
    across seeds as a band."""
    plt = pyplot()
    if plt is None:
        return
    fig, ax = plt.subplots(figsize=(9, 5))
    for name, r in data.items():
        width = r["window"]
        points = [(width * (i + 0.5), w) for i, w in enumerate(r["windows"]) if w]
        xs = [x for x, _ in points]
        (line,) = ax.plot(xs, [w[0] for _, w in points], marker="o", label=f"{name} ({r['seeds']} seeds)")
        ax.fill_between(xs, [w[1] for _, w in points], [w[2] for _, w in points],
                        color=line.get_color(), alpha=0.12)
    ax.axhline(200, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("env steps (guide steps included), window centre")
    ax.set_ylabel("mean full-check validation score in the window")
    ax.set_ylim(-300, 300)
    ax.set_title("When the demonstrations fade: mean across seeds, band = 95% interval")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    save_figure(fig, png)


def steps_to(rows: list[tuple[int, float]], score: float) -> float:
    """Env steps at the first check scoring `score` or more (inf: never)."""
    return next((float(s) for s, v in rows if v >= score), math.inf)


def curve(rows: list[tuple[int, float]], budget: int, grid: int = GRID) -> list[float]:
    """The validation score on a grid of env steps: the last check at or
    before each grid point (the first check's score before it)."""
    out = []
    for g in range(grid, budget + 1, grid):
        seen = [v for s, v in rows if s <= g]
        out.append(seen[-1] if seen else rows[0][1])
    return out


def area(rows: list[tuple[int, float]], budget: int, grid: int = GRID) -> float:
    """Mean validation score over training (the area under the curve)."""
    return statistics.fmean(curve(rows, budget, grid))


def bootstrap(values: list[float], stat=statistics.fmean) -> tuple[float, float, float]:
    """(statistic, low, high): a 95% percentile bootstrap across seeds."""
    rng = random.Random(0)
    draws = sorted(stat([rng.choice(values) for _ in values]) for _ in range(RESAMPLES))
    return stat(values), draws[int(0.025 * RESAMPLES)], draws[int(0.975 * RESAMPLES) - 1]


def median_inf(values: list[float]) -> float:
    return statistics.median(values)


def fmt_steps(v: float) -> str:
    return "never" if math.isinf(v) else f"{v / 1000:.0f}k"


def fmt(t: tuple[float, float, float], steps: bool = False, digits: int = 1) -> str:
    f = fmt_steps if steps else (lambda v: f"{v:.{digits}f}")
    return f"{f(t[0])} [{f(t[1])}, {f(t[2])}]"


def seed_dirs(run: Path) -> list[Path]:
    return sorted(
        (d for d in run.glob("seed-*") if (d / "validation.csv").exists()),
        key=lambda d: int(d.name.split("-")[1]),
    )


def budget_of(run: Path) -> int:
    for line in (run / "config.toml").read_text().splitlines():
        if line.startswith("env_steps"):
            return int(line.split("=")[1])
    return BUDGET


def sweep(root: Path) -> None:
    print("| combination | seeds | best validation score | mean validation score (area) | env steps to 200 (median) |")
    print("| --- | --- | --- | --- | --- |")
    for run in sorted(p for p in root.iterdir() if (p / "run.toml").exists()):
        budget = budget_of(run)
        rows = [checks(d) for d in seed_dirs(run)]
        best = statistics.fmean(max(v for _, v in r) for r in rows)
        auc = statistics.fmean(area(r, budget) for r in rows)
        to200 = median_inf([steps_to(r, 200.0) for r in rows])
        print(f"| {run.name} | {len(rows)} | {best:.1f} | {auc:.1f} | {fmt_steps(to200)} |")


def study_rows(root: Path, grid: int = GRID) -> dict[str, dict]:
    rows = {}
    for run in sorted(p for p in root.iterdir() if (p / "run.toml").exists()):
        dirs = [d for d in seed_dirs(run) if (d / "result.json").exists()]
        if not dirs:
            continue
        budget = budget_of(run)
        val = [checks(d) for d in dirs]
        results = [json.loads((d / "result.json").read_text()) for d in dirs]
        bad = []
        for r in results:
            eps = r["evaluation"]["episodes"]
            bad.append(sum(e["termination"] in BAD or e["truncated"] for e in eps) / len(eps))
        rows[run.name] = {
            "seeds": len(dirs),
            "budget": budget,
            "curves": [curve(v, budget, grid) for v in val],
            "to200": [steps_to(v, 200.0) for v in val],
            "area": [area(v, budget, grid) for v in val],
            "score": [r["evaluation"]["metrics"]["average_score"]["mean"] for r in results],
            "success": [r["evaluation"]["metrics"]["probability_of_success"]["mean"] for r in results],
            "bad": bad,
        }
    return rows


BAD = ("crashed", "out_of_bounds", "out-of-bounds", "outofbounds", "time-limit")


def report_rows(data: Path, pairs: list[str]) -> dict[str, dict]:
    """Rows from a reproduce report's tables: EXPERIMENT=ROW each."""
    rows = {}
    for pair in pairs:
        experiment, name = pair.split("=", 1)
        val: dict[int, list[tuple[int, float]]] = {}
        with open(data / "validation-checks.csv", newline="") as f:
            for r in csv.DictReader(f):
                if r["experiment"] == experiment:
                    val.setdefault(int(r["seed"]), []).append((int(r["env_steps"]), float(r["score"])))
        test: dict[int, list[dict]] = {}
        with open(data / "evaluation-episodes.csv", newline="") as f:
            for r in csv.DictReader(f):
                if r["agent"] == experiment and float(r["epsilon"]) == 0.0:
                    test.setdefault(int(r["seed"]), []).append(r)
        seeds = sorted(val)
        if not seeds:
            sys.exit(f"{data}: no experiment {experiment!r} in validation-checks.csv")
        rows[name] = {
            "seeds": len(seeds),
            "budget": BUDGET,
            "curves": [curve(val[s], BUDGET) for s in seeds],
            "to200": [steps_to(val[s], 200.0) for s in seeds],
            "area": [area(val[s], BUDGET) for s in seeds],
            "score": [statistics.fmean(float(e["score"]) for e in test[s]) for s in seeds],
            "success": [statistics.fmean(float(e["success"]) for e in test[s]) for s in seeds],
            "bad": [statistics.fmean(e["outcome"] in BAD for e in test[s]) for s in seeds],
        }
    return rows


# (row, its baseline) for every verdict.
BASELINE = [
    ("dqn-demos", "dqn"),
    ("dqn-guided-explore", "dqn"),
    ("dqn-jumpstart", "dqn"),
    ("dqn-strong", "dqn"),
    ("dqn-strong-demos", "dqn-strong"),
    ("dqn-strong-guided-explore", "dqn-strong"),
    ("dqn-strong-jumpstart", "dqn-strong"),
    ("dqn-strong-demos", "dqn"),
]


def faster(row: dict, base: dict) -> tuple[str, str]:
    """Learns faster: median env steps to a validation score of 200, with
    intervals. Held: the intervals separate in the guide's favour; weak:
    only the medians point that way; not held: otherwise."""
    r, b = bootstrap(row["to200"], median_inf), bootstrap(base["to200"], median_inf)
    if r[2] < b[1]:
        verdict = "held"
    elif r[0] < b[0]:
        verdict = "weak"
    else:
        verdict = "not held"
    return verdict, f"{fmt(r, steps=True)} against {fmt(b, steps=True)}"


def no_bias(row: dict, base: dict) -> tuple[str, str]:
    """No lasting bias: the final test score is not below the baseline's
    interval. Held: its mean is at or above the baseline's lower bound;
    not held: its whole interval is below that bound; weak: otherwise."""
    r, b = bootstrap(row["score"]), bootstrap(base["score"])
    if r[0] >= b[1]:
        verdict = "held"
    elif r[2] < b[1]:
        verdict = "not held"
    else:
        verdict = "weak"
    return verdict, f"{fmt(r)} against {fmt(b)}"


def study(root: Path, md: Path | None, png: Path | None, extra: dict[str, dict]) -> None:
    rows = {**extra, **study_rows(root)}
    lines = [
        "| row | seeds | env steps to 200 (median) | mean validation score (area) | test score | success | crashes + hovers |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in rows.items():
        lines.append(
            f"| {name} | {r['seeds']} | {fmt(bootstrap(r['to200'], median_inf), steps=True)} "
            f"| {fmt(bootstrap(r['area']))} | {fmt(bootstrap(r['score']))} "
            f"| {fmt(bootstrap(r['success']), digits=2)} | {fmt(bootstrap(r['bad']), digits=3)} |"
        )
    lines += ["", "| claim | verdict | evidence |", "| --- | --- | --- |"]
    for name, base in BASELINE:
        if name not in rows or base not in rows:
            continue
        for claim, rule in (("learns faster than", faster), ("leaves no lasting bias against", no_bias)):
            verdict, evidence = rule(rows[name], rows[base])
            seeds = min(rows[name]["seeds"], rows[base]["seeds"])
            note = "" if seeds >= 10 else f" (only {seeds} seeds: not a verdict)"
            lines.append(f"| {name} {claim} {base} | {verdict}{note} | {evidence} |")
    emit(lines, md)
    if png:
        draw(rows, png)


def draw(rows: dict[str, dict], png: Path, grid: int = GRID, until: int | None = None,
         title: str = "Guidance from the landing controller",
         marks: list[tuple[int, str]] = ()) -> None:
    """Each row's validation curve on its grid (up to `until` env steps),
    mean across seeds with a quartile band, and vertical `marks`."""
    plt = pyplot()
    if plt is None:
        return
    fig, ax = plt.subplots(figsize=(9, 5.5))
    for name, r in rows.items():
        n = len(r["curves"][0]) if until is None else min(len(r["curves"][0]), until // grid)
        steps = [grid * (i + 1) for i in range(n)]
        cols = list(zip(*r["curves"]))[:n]
        mean = [statistics.fmean(c) for c in cols]
        low = [sorted(c)[max(0, len(c) // 4)] for c in cols]
        high = [sorted(c)[min(len(c) - 1, (3 * len(c)) // 4)] for c in cols]
        (line,) = ax.plot(steps, mean, label=f"{name} ({r['seeds']} seeds)")
        ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.15)
    for at, label in marks:
        ax.axvline(at, color="black", lw=0.8, ls=":")
        ax.text(at, -280, " " + label, rotation=90, fontsize=7, va="bottom")
    ax.axhline(200, color="grey", lw=0.8, ls="--")
    if until is not None:
        ax.set_xlim(0, until)
    ax.set_xlabel("env steps (guide steps included)")
    ax.set_ylabel("greedy validation score (20 episodes)")
    ax.set_ylim(-300, 320)
    ax.set_title(f"{title}: mean across seeds, band = quartiles")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    save_figure(fig, png)


def bias(path: Path, png: Path | None) -> None:
    """Each rule's mean value-estimation bias (Q - return) across seeds, per
    measurement (the value_bias example measures every 25,000 env steps)."""
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if not math.isnan(float(r["bias"]))]
    every = 25_000
    table: dict[str, dict[int, list[float]]] = {}
    for r in rows:
        at = round(int(r["env_steps"]) / every) * every
        table.setdefault(r["rule"], {}).setdefault(at, []).append(float(r["bias"]))
    points = sorted({at for per in table.values() for at in per})
    print("| rule | " + " | ".join(f"{p // 1000}k" for p in points) + " |")
    print("| --- |" + " --- |" * len(points))
    for rule, per in table.items():
        cells = [f"{statistics.fmean(per[p]):+.1f}" if p in per else "-" for p in points]
        print(f"| {rule} | " + " | ".join(cells) + " |")
    if not png:
        return
    plt = pyplot()
    if plt is None:
        return
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for rule, per in table.items():
        xs = sorted(per)
        ax.plot(xs, [statistics.fmean(per[x]) for x in xs], marker="o", ms=3, label=rule)
    ax.axhline(0, color="grey", lw=0.8)
    ax.set_xlabel("env steps")
    ax.set_ylabel("mean Q(s, a) - discounted return")
    ax.set_title("Value-estimation bias of each target rule (greedy episodes, mean across seeds)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, png)


# The fewest env steps to an evaluation average of 200 published, and
# where (heuristic-rl-anchors: DI-engine's docs, the SQL policy page's
# table); drawn on the figure as marks, not as runs of ours.
PUBLISHED = [
    (83_016, "DI-engine DQN, no demonstrations (1 run)"),
    (31_376, "DI-engine SQIL, expert demonstrations"),
]

# The row each efficient preset is judged against: its base in the guide
# study, whose table (results/guide/README.md) gives the median env steps
# to 200 across 10 seeds with a 95% interval (checks every 30 episodes).
EFFICIENT_BASE = {"dqn-efficient": "dqn-strong", "dqn-guided-efficient": "dqn-strong-demos"}


def guide_study_to200(readme: Path, row: str) -> tuple[float, float, float]:
    """(median, low, high) env steps to 200 of `row` in the guide study's table."""
    for line in readme.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) > 2 and cells[0] == row and cells[1] == "10":
            median, low, high = (float(v.rstrip("k]").lstrip("[")) * 1000
                                 for v in cells[2].replace(",", "").split())
            return median, low, high
    sys.exit(f"{readme}: no row {row!r}")


def controller(data: Path) -> dict[str, float]:
    """Gymnasium's landing controller on the held-out test episodes (reset
    seeds from 2^40, the ones every seed's evaluation flies), as the full
    report recorded it (`gym-heuristic` in evaluation-episodes.csv)."""
    with open(data / "evaluation-episodes.csv", newline="") as f:
        eps = [r for r in csv.DictReader(f) if r["agent"] == "gym-heuristic"]
    return {
        "episodes": len(eps),
        "score": statistics.fmean(float(e["score"]) for e in eps),
        "success": statistics.fmean(float(e["success"]) for e in eps),
        "bad": statistics.fmean(e["outcome"] in BAD for e in eps),
    }


def replay_ratio(run: Path) -> float:
    """Updates per env step: `gradient_steps / learn_every` of the run's
    configuration."""
    import tomllib

    config = tomllib.loads((run / "config.toml").read_text())
    return config.get("gradient_steps", 1) / config.get("learn_every", 1)


def no_fall(run: Path, budget: int, grid: int = 2_500) -> dict:
    """The "no fall" goal's measure: the across-seed mean of each seed's
    latest full check on a grid, its first 200 and its lowest point after."""
    per_seed = [latest_on_grid(full_checks(d), budget, grid) for d in seed_dirs(run)]
    means = [statistics.fmean(c) if not any(math.isnan(v) for v in c) else -math.inf
             for c in zip(*per_seed)]
    return fall(means, grid)


def efficient(root: Path, md: Path | None, png: Path | None, out_json: Path | None) -> None:
    """The rows of "Learning to land in few steps", their verdicts against
    the guide study's rows and the controller, and the figure over the
    first 150,000 steps."""
    rows = study_rows(root, grid=2_500)
    results = Path(__file__).resolve().parent.parent / "results"
    readme = results / "guide/README.md"
    teacher = controller(results / "full/data")
    lines = [
        "| row | seeds | budget | updates per env step | env steps to 200 (median) | test score "
        "| success | crashes + hovers | lowest grid mean after 200 (at) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    data: dict[str, dict] = {}
    for name, r in rows.items():
        to200, score = bootstrap(r["to200"], median_inf), bootstrap(r["score"])
        success, bad = bootstrap(r["success"]), bootstrap(r["bad"])
        ratio = replay_ratio(root / name)
        low = no_fall(root / name, r["budget"])
        low_text = "-" if low["lowest_after"] is None else f"{low['lowest_after']:.1f} ({low['lowest_at'] / 1000:g}k)"
        lines.append(
            f"| {name} | {r['seeds']} | {r['budget'] // 1000}k | {ratio:g} | {fmt(to200, steps=True)} "
            f"| {fmt(score)} | {fmt(success, digits=2)} | {fmt(bad, digits=3)} | {low_text} |"
        )
        data[name] = {"seeds": r["seeds"], "budget": r["budget"], "to200": r["to200"],
                      "score": r["score"], "success": r["success"], "bad": r["bad"],
                      "to200_median": list(to200), "score_mean": list(score),
                      "success_mean": list(success), "bad_mean": list(bad),
                      "updates_per_env_step": ratio, "no_fall": low}
    lines += ["", "| claim | verdict | evidence |", "| --- | --- | --- |"]
    for name, base in EFFICIENT_BASE.items():
        if name not in rows:
            continue
        ours, theirs = bootstrap(rows[name]["to200"], median_inf), guide_study_to200(readme, base)
        verdict = "held" if ours[2] < theirs[1] else "weak" if ours[0] < theirs[0] else "not held"
        seeds = rows[name]["seeds"]
        note = "" if seeds >= 10 else f" (only {seeds} seeds: not a verdict)"
        lines.append(f"| {name} reaches 200 in fewer env steps than {base} | {verdict}{note} "
                     f"| {fmt(ours, steps=True)} against {fmt(theirs, steps=True)} |")
        data[name]["against"] = {"row": base, "to200": list(theirs), "verdict": verdict}
    if "dqn-guided-efficient" in rows:
        score = bootstrap(rows["dqn-guided-efficient"]["score"])
        verdict = "held" if score[1] > teacher["score"] else "weak" if score[0] > teacher["score"] else "not held"
        seeds = rows["dqn-guided-efficient"]["seeds"]
        note = "" if seeds >= 10 else f" (only {seeds} seeds: not a verdict)"
        lines.append(f"| dqn-guided-efficient beats its teacher (test score above the controller's "
                     f"on the same episodes) | {verdict}{note} | {fmt(score)} against {teacher['score']:.1f} |")
        data["dqn-guided-efficient"]["beats_teacher"] = verdict
    lines += ["", f"The controller on the same {teacher['episodes']} held-out episodes: score "
              f"{teacher['score']:.1f}, success {teacher['success']:.2f}, crashes + hovers "
              f"{teacher['bad']:.3f} (results/full/data, `gym-heuristic`)."]
    data["controller"] = teacher
    emit(lines, md, out_json, data)
    if png:
        draw(rows, png, grid=2_500, until=150_000, title="Learning to land in few steps",
             marks=PUBLISHED)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="what", required=True)
    s = sub.add_parser("sweep")
    s.add_argument("root", type=Path)
    t = sub.add_parser("study")
    t.add_argument("root", type=Path)
    t.add_argument("--md", type=Path)
    t.add_argument("--png", type=Path)
    t.add_argument("--from-report", nargs="+", metavar="DATA EXPERIMENT=ROW")
    e = sub.add_parser("efficient")
    e.add_argument("root", type=Path)
    e.add_argument("--md", type=Path)
    e.add_argument("--png", type=Path)
    e.add_argument("--json", type=Path)
    f = sub.add_parser("fade")
    f.add_argument("root", type=Path)
    f.add_argument("--md", type=Path)
    f.add_argument("--png", type=Path)
    f.add_argument("--json", type=Path)
    f.add_argument("--all-checks", action="store_true",
                   help="raced checks too (their score: the mean of the episodes they played)")
    f.add_argument("--window", type=int, default=25_000,
                   help="env steps per window of the table (default 25000)")
    b = sub.add_parser("bias")
    b.add_argument("csv", type=Path)
    b.add_argument("--png", type=Path)
    args = parser.parse_args()
    if args.what == "sweep":
        sweep(args.root)
    elif args.what == "bias":
        bias(args.csv, args.png)
    elif args.what == "fade":
        fade(args.root, args.md, args.png, args.json, args.all_checks, width=args.window)
    elif args.what == "efficient":
        efficient(args.root, args.md, args.png, args.json)
    else:
        extra = {}
        if args.from_report:
            extra = report_rows(Path(args.from_report[0]), args.from_report[1:])
        study(args.root, args.md, args.png, extra)


if __name__ == "__main__":
    main()
