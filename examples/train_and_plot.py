#!/usr/bin/env python3
"""Train two agents from Python, plot their validation curves and print
the paper's four metrics: plain DQN against the paper's own Double DQN
(Algorithm 2, lunarlab's strongest agent), under lunarlab's protocol (a
budget of environment steps, validation checks, the best-validated weights
evaluated on held-out episodes).

    pip install . matplotlib pandas          # both optional
    python examples/train_and_plot.py                    # 3 seeds, 500k env steps each
    python examples/train_and_plot.py --budget short     # 100k steps each
    python examples/train_and_plot.py --seeds 5 --out runs/example

Run it again to reuse finished runs; Ctrl-C checkpoints, and running it
again resumes. Without matplotlib it prints the table and skips the plot.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

import lunarlab

PRESETS = {"dqn": "DQN", "double-dqn-paper": "Double DQN (the paper's Algorithm 2)"}
# Environment-step budgets per seed (the protocol's own is 500k); `tiny` is
# the test suite's smoke test, too short to learn anything.
BUDGETS: dict[str, dict[str, Any]] = {
    "full": {},
    "short": {"stop": {"env_steps": 100_000}},
    "tiny": {"stop": {"env_steps": 1_500}, "validation": {"every": 3, "episodes": 2}},
}


def trained(preset: str, seeds: int, out: Path, budget: str) -> lunarlab.Run:
    """The run of `preset`, reused (and resumed) if it is already there."""
    path = out / preset
    if path.is_dir():
        return lunarlab.open_run(path).resume()
    return lunarlab.train(preset, seeds=range(seeds), out=path, protocol="lunarlab",
                          config=BUDGETS[budget])


def plot(runs: dict[str, lunarlab.Run], path: Path) -> bool:
    """Each run's validation checks against env steps, one line per seed,
    the full checks (the ones that can be selected) marked; a check that
    racing stopped early scores its first episodes only. False if
    matplotlib is missing."""
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for (preset, run), color in zip(runs.items(), ("tab:blue", "tab:orange")):
        for k, seed in enumerate(run.seeds):
            checks = run.validation(seed)
            full = np.array([p is None or p != p for p in checks["played"]], dtype=bool)
            ax.plot(checks["env_steps"], checks["score"], color=color, alpha=0.5, linewidth=1,
                    label=PRESETS[preset] if k == 0 else None)
            ax.plot(checks["env_steps"][full], checks["score"][full], "o", color=color,
                    markersize=3)
    ax.axhline(200, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel("training environment steps")
    ax.set_ylabel("validation score (mean over checks' episodes)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="full")
    parser.add_argument("--out", type=Path, default=Path("runs/example"))
    args = parser.parse_args()

    runs = {preset: trained(preset, args.seeds, args.out, args.budget) for preset in PRESETS}
    for preset, run in runs.items():
        evaluation = run.evaluation()
        print(f"\n{PRESETS[preset]}: {len(run.seeds)} seeds x "
              f"{evaluation.episodes_per_seed} held-out episodes")
        print(evaluation)
    figure = args.out / "validation.png"
    if plot(runs, figure):
        print(f"\nwrote {figure}")
    else:
        print("\nmatplotlib is not installed: no plot (pip install matplotlib)")


if __name__ == "__main__":
    main()
