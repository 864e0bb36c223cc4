#!/usr/bin/env python3
"""One gymnasium episode on lunarlab's Lunar Lander, flown by gymnasium's
landing controller: prints the return, the length and how it ended.

    pip install .
    python3 examples/episode.py            # seed 0
    python3 examples/episode.py --seed 3 --continuous
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import lunarlab  # registers lunarlab/LunarLander-v3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--continuous", action="store_true")
    args = parser.parse_args()

    env = gym.make("lunarlab/LunarLander-v3", continuous=args.continuous)
    obs, info = env.reset(seed=args.seed)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(
            lunarlab.heuristic_action(obs, continuous=args.continuous)
        )
        total += reward
        steps += 1
        if terminated or truncated:
            break
    ending = "landed" if terminated and reward == 100 else "crashed" if terminated else "timed out"
    print(f"seed {args.seed}: return {total:.4f} in {steps} steps ({ending})")


if __name__ == "__main__":
    main()
