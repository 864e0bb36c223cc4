#!/usr/bin/env python3
"""Replays racing rules on full validation traces, to choose the racing
constants on validation episodes only (never a test episode).

A trace (the `validation_trace` example) holds every episode of every full
check of a seed. A check of plain DQN touches no training state, so the
checks a raced schedule starts are exactly the trace's, and a racing rule
can be replayed on them: which checks it stops and after how many episodes,
the validation env steps it saves, and which check it selects (the best
full one) against the one full checks select.

    python3 scripts/validation-race-sim.py results/validation/data/trace-dqn-10[01].csv

Prints, per rule, the validation env steps played as a share of the full
schedule's and of training's, the checks raced out, the checks raced out
that would have become the best ("lost"), and per seed the selected
check's full 20-episode score under racing and under full checks.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from collections import defaultdict


def load(path: str):
    """Per seed: [(episode, env_steps, [scores], [lengths], full mean)] in
    check order."""
    by = defaultdict(lambda: defaultdict(list))
    info = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            seed, check = int(r["seed"]), int(r["check"])
            by[seed][check].append((float(r["score"]), int(r["length"])))
            info[(seed, check)] = (int(r["episode"]), int(r["env_steps"]))
    out = {}
    for seed, checks in by.items():
        out[seed] = [
            (*info[(seed, c)], [s for s, _ in eps], [l for _, l in eps], sum(s for s, _ in eps) / len(eps))
            for c, eps in sorted(checks.items())
        ]
    return out


def unpaired(first: int, z: float):
    """The rule `lunarlab_train::Race::stops` implements."""

    def stops(scores, best_scores, n_all, target):
        n = len(scores)
        if n < max(first, 2) or n >= n_all:
            return False
        mean = sum(scores) / n
        var = sum((x - mean) ** 2 for x in scores) / (n - 1)
        return mean + z * math.sqrt(var / n * (1 - n / n_all)) < target

    return stops


def paired(first: int, z: float):
    """The same bound on the difference to the best check, episode by
    episode (the same reset seeds): a candidate, not implemented."""

    def stops(scores, best_scores, n_all, target):
        n = len(scores)
        if n < max(first, 2) or n >= n_all:
            return False
        d = [x - b for x, b in zip(scores, best_scores)]
        mean = sum(d) / n
        var = sum((x - mean) ** 2 for x in d) / (n - 1)
        best_mean = sum(best_scores) / n_all
        return best_mean + mean + z * math.sqrt(var / n * (1 - n / n_all)) < target

    return stops


def replay(checks, stops, floor=-math.inf):
    """(steps played, steps of full checks, raced, lost, selected index, rows)."""
    best = None
    played = full_steps = raced = lost = 0
    rows = []
    for i, (_, env_steps, scores, lengths, _) in enumerate(checks):
        n_all = len(scores)
        full_steps += sum(lengths)
        n = n_all
        if best is not None:
            for k in range(1, n_all):
                if stops(scores[:k], checks[best][2], n_all, max(checks[best][4], floor)):
                    n = k
                    break
        played += sum(lengths[:n])
        mean_full = sum(scores) / n_all
        if n < n_all:
            raced += 1
            if mean_full > checks[best][4]:
                lost += 1
            rows.append((env_steps, sum(scores[:n]) / n))
        else:
            rows.append((env_steps, mean_full))
            if best is None or mean_full > checks[best][4]:
                best = i
    return played, full_steps, raced, lost, best, rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("traces", nargs="+")
    parser.add_argument("--first", type=int, nargs="+", default=[4, 5, 6])
    parser.add_argument("--z", type=float, nargs="+", default=[1.5, 2.0, 2.5, 3.0])
    parser.add_argument(
        "--floor",
        type=float,
        nargs="+",
        default=[-math.inf],
        help="also race against at least this score (a variant, not implemented)",
    )
    parser.add_argument("--paired", action="store_true", help="also the paired variant")
    args = parser.parse_args()
    traces = {}
    for path in args.traces:
        traces.update(load(path))
    rules = [("full checks", None, -math.inf)]
    for floor in args.floor:
        for first in args.first:
            for z in args.z:
                tail = "" if floor == -math.inf else f" floor={floor:g}"
                rules.append((f"first={first} z={z}{tail}", unpaired(first, z), floor))
                if args.paired:
                    rules.append((f"paired first={first} z={z}{tail}", paired(first, z), floor))
    print(
        "| rule | validation steps / full checks' | validation steps / training | checks raced "
        "| raced that would have been the best | selected check per seed: full score @ episode "
        "| env steps to a check of 200 per seed |"
    )
    print("| --- | ---: | ---: | ---: | ---: | --- | --- |")
    for name, rule, floor in rules:
        tot_played = tot_full = tot_train = tot_raced = tot_lost = tot_checks = 0
        chosen, to200 = [], []
        for seed, checks in sorted(traces.items()):
            played, full, raced, lost, best, rows = replay(checks, rule or (lambda *a: False), floor)
            tot_played += played
            tot_full += full
            tot_train += checks[-1][1]
            tot_raced += raced
            tot_lost += lost
            tot_checks += len(checks)
            chosen.append(f"{checks[best][4]:.1f} @ {checks[best][0]}")
            to200.append(str(next((s for s, v in rows if v >= 200), "never")))
        print(
            f"| {name} | {tot_played / tot_full:.3f} | {tot_played / tot_train:.3f} | "
            f"{tot_raced}/{tot_checks} | {tot_lost} | {', '.join(chosen)} | {', '.join(to200)} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
