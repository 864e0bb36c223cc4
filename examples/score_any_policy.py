#!/usr/bin/env python3
"""Stable-Baselines3's DQN scored by the paper's four metrics beside a
lunarlab run and gymnasium's landing controller, on the same held-out
episodes, with intervals across training seeds:

    pip install . stable-baselines3          # torch comes with it
    python examples/score_any_policy.py --steps 50000 --seeds 3

Each seed trains SB3's DQN (RL Zoo's hyperparameters, as examples/sb3_dqn.py)
and lunarlab's `dqn` preset under lunarlab's protocol for the same env-step
budget on `lunarlab/LunarLander-v3`; `lunarlab.evaluate` flies every SB3
model (one per seed, so the interval is across seeds, as a run's is), the
lunarlab run's agents and the controller on episodes 2^40 on, and
`lunarlab.compare` puts them in one table.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import gymnasium as gym
import torch
from sb3_dqn import rl_zoo_dqn  # examples/sb3_dqn.py, beside this script

import lunarlab


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--out", type=Path, default=None, help="the lunarlab run's folder (default: a temporary one)")
    args = parser.parse_args()
    torch.set_num_threads(1)

    models = [
        rl_zoo_dqn(gym.make("lunarlab/LunarLander-v3"), seed).learn(total_timesteps=args.steps)
        for seed in range(args.seeds)
    ]
    out = args.out or Path(tempfile.mkdtemp()) / "dqn"
    run = lunarlab.train("dqn", seeds=range(args.seeds), out=out, protocol="lunarlab",
                         config={"stop": {"env_steps": args.steps}}, eval_episodes=args.episodes)
    table = lunarlab.compare({
        f"SB3 DQN, {args.steps:,} env steps": lunarlab.evaluate(models, episodes=args.episodes),
        f"lunarlab dqn, {args.steps:,} env steps": lunarlab.evaluate(run, episodes=args.episodes),
        "gymnasium's landing controller": lunarlab.evaluate(lunarlab.heuristic_action, episodes=args.episodes),
    })
    print(table.to_string() if hasattr(table, "to_string") else table)


if __name__ == "__main__":
    main()
