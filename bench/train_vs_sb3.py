#!/usr/bin/env python3
"""DQN training speed, env steps per second: lunarlab against Stable-Baselines3,
both with the paper's hyperparameters, and print the ratios.

The paper's setup on both sides: MLP 8 -> 256 -> 128 -> 64 -> 4, Adam lr 5e-4,
replay 10,000, batch 64, one update every 4 env steps, soft target update
tau = 1e-3 after each, gamma 0.99, epsilon-greedy from 1.0. lunarlab decays
epsilon by 0.995 per episode as the paper does; SB3 only has a linear schedule
in steps, so it goes from 1.0 to 0.1 over the run, about where the paper's
decay is after the same number of steps. SB3 trains on gymnasium's
LunarLander-v3 (its usual setting); lunarlab on its own env. Both start from
a fresh agent and play --steps env steps; the time is the whole training loop
(env, actions, replay, updates).

Each row uses the same thread count on both sides: torch.set_num_threads(n),
and lunarlab's DqnAgent::set_threads(n) (the same bits on either). The
comparison is repeated --repeats times, the two sides interleaved; the
median is printed.

    python3 bench/train_vs_sb3.py                  # creates .venv-sb3 on first use
    python3 bench/train_vs_sb3.py --steps 20000 --threads 1
"""

import argparse
import json
import statistics
import subprocess
import time
from pathlib import Path

from _venvs import reexec_in

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv-sb3"
REQUIREMENTS = Path(__file__).resolve().parent / "requirements-sb3.txt"


def ensure_venv():
    """Re-runs this script inside its virtualenv, creating it if needed."""
    reexec_in(VENV, REQUIREMENTS, "Stable-Baselines3")


def sb3_steps_per_s(steps, threads, seed):
    import gymnasium as gym
    import torch
    from stable_baselines3 import DQN

    torch.set_num_threads(threads)
    model = DQN(
        "MlpPolicy",
        gym.make("LunarLander-v3"),
        learning_rate=5e-4,
        buffer_size=10_000,
        learning_starts=64,
        batch_size=64,
        tau=1e-3,
        gamma=0.99,
        train_freq=4,
        gradient_steps=1,
        target_update_interval=4,
        exploration_fraction=1.0,
        exploration_initial_eps=1.0,
        exploration_final_eps=0.1,
        policy_kwargs={"net_arch": [256, 128, 64]},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    started = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - started)


def build_rust():
    subprocess.run(["cargo", "build", "--quiet", "--release", "-p", "lunarlab-dqn", "--example", "bench_train"],
                   cwd=ROOT, check=True)
    return ROOT / "target" / "release" / "examples" / "bench_train"


def lunarlab_steps_per_s(binary, steps, threads, seed):
    """(env steps per second, the kernel path that ran)."""
    out = subprocess.run([str(binary), "--steps", str(steps), "--threads", str(threads), "--seed", str(seed)],
                         cwd=ROOT, check=True, capture_output=True, text=True).stdout
    row = json.loads(out.strip().splitlines()[-1])
    return row["steps_per_s"], row["path"]


def cpu_name():
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown CPU"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=30_000, help="env steps per training run")
    parser.add_argument("--threads", default="1,2", help="thread counts to compare, e.g. 1 or 1,2")
    parser.add_argument("--repeats", type=int, default=2, help="interleaved repeats of the whole comparison")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    ensure_venv()
    import stable_baselines3
    import torch

    thread_counts = [int(t) for t in args.threads.split(",")]
    binary = build_rust()
    runs = {t: ([], []) for t in thread_counts}
    for _ in range(args.repeats):
        for threads in thread_counts:
            ours, path = lunarlab_steps_per_s(binary, args.steps, threads, args.seed)
            runs[threads][0].append(ours)
            runs[threads][1].append(sb3_steps_per_s(args.steps, threads, args.seed))
    print(f"{cpu_name()}, lunarlab kernel path {path} (LUNARLAB_KERNELS forces one)")
    print(f"DQN, the paper's hyperparameters, {args.steps} env steps from scratch; Stable-Baselines3"
          f" {stable_baselines3.__version__}, torch {torch.__version__}; median of {args.repeats} interleaved repeats")
    print(f"{'threads':>8}{'lunarlab steps/s':>18}{'SB3 steps/s':>14}{'ratio':>9}")
    rows = []
    for threads in thread_counts:
        ours = statistics.median(runs[threads][0])
        theirs = statistics.median(runs[threads][1])
        print(f"{threads:>8}{ours:>18.0f}{theirs:>14.0f}{ours / theirs:>8.1f}x")
        rows.append({"threads": threads, "lunarlab_steps_per_s": round(ours), "sb3_steps_per_s": round(theirs),
                     "ratio": round(ours / theirs, 1)})
    if args.json:
        args.json.write_text(json.dumps({"cpu": cpu_name(), "path": path, "steps": args.steps, "sb3": stable_baselines3.__version__,
                                         "torch": torch.__version__, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
