#!/usr/bin/env python3
"""Stable-Baselines3's DQN on lunarlab's Lunar Lander, as a drop-in for
gymnasium's: the same script trains on either, so their learning and speed
can be compared side by side.

    pip install . stable-baselines3          # torch comes with it
    python examples/sb3_dqn.py                           # lunarlab's env
    python examples/sb3_dqn.py --env LunarLander-v3      # gymnasium's (needs gymnasium[box2d])

Hyperparameters are RL Zoo's for DQN on LunarLander. After training, the
greedy policy plays held-out episodes (reset seeds from 2**40, apart from the
training seeds) and the script prints one JSON line: training steps/s, mean
score, and the share of episodes scoring 200 or more.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import DQN

import lunarlab  # noqa: F401  (registers lunarlab/LunarLander-v3)

HELD_OUT_SEED_BASE = 2**40


def rl_zoo_dqn(env: gym.Env, seed: int) -> DQN:
    """SB3's DQN with RL Zoo's hyperparameters for LunarLander."""
    return DQN(
        "MlpPolicy",
        env,
        learning_rate=6.3e-4,
        batch_size=128,
        buffer_size=50_000,
        learning_starts=0,
        gamma=0.99,
        target_update_interval=250,
        train_freq=4,
        gradient_steps=-1,
        exploration_fraction=0.12,
        exploration_final_eps=0.1,
        policy_kwargs={"net_arch": [256, 256]},
        seed=seed,
        verbose=0,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="lunarlab/LunarLander-v3")
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--eval-episodes", type=int, default=50)
    args = parser.parse_args()
    torch.set_num_threads(1)

    model = rl_zoo_dqn(gym.make(args.env), args.seed)
    started = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    seconds = time.perf_counter() - started

    test = gym.make(args.env)
    scores = []
    for k in range(args.eval_episodes):
        obs, _ = test.reset(seed=HELD_OUT_SEED_BASE + k)
        score, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = test.step(int(action))
            score += float(reward)
            done = terminated or truncated
        scores.append(score)
    print(json.dumps({
        "env": args.env,
        "steps": args.steps,
        "seed": args.seed,
        "train_seconds": round(seconds, 1),
        "train_steps_per_s": round(args.steps / seconds, 1),
        "eval_episodes": args.eval_episodes,
        "mean_score": round(float(np.mean(scores)), 2),
        "success_rate": float(np.mean(np.asarray(scores) >= 200)),
    }))


if __name__ == "__main__":
    main()
