#!/usr/bin/env python3
"""Training speed, env steps per second: lunarlab against Stable-Baselines3
for DQN, SAC and TD3, each with the same hyperparameters on both sides, side
by side in one run, and print the ratios.

DQN (the paper's setup on both sides): MLP 8 -> 256 -> 128 -> 64 -> 4, Adam
lr 5e-4, replay 10,000, batch 64, one update every 4 env steps, soft target
update tau = 1e-3 after each, gamma 0.99, epsilon-greedy from 1.0. lunarlab
decays epsilon by 0.995 per episode as the paper does; SB3 only has a linear
schedule in steps, so it goes from 1.0 to 0.1 over the run, about where the
paper's decay is after the same number of steps. SB3 trains on gymnasium's
LunarLander-v3 (its usual setting); lunarlab on its own env.

SAC and TD3 (SB3's defaults on both sides): SAC with [256, 256] actor and
twin critics, Adam 3e-4, replay 1e6, batch 256, tau 0.005, gamma 0.99,
learned entropy coefficient; TD3 with [400, 300], Adam 1e-3, Gaussian action
noise 0.1 (SB3's default is none; RL Zoo's and lunarlab's is 0.1), policy
delay 2, target noise 0.2 clipped at 0.5. Both: 100 uniformly random steps,
then one update per env step (train_freq=1, gradient_steps=1), device cpu.
SB3 trains on gymnasium's LunarLanderContinuous-v3, lunarlab on its own env
(crates/lunarlab-ac/examples/bench_train_ac.rs). After each run both sides time
200 more updates alone (SB3's model.train, lunarlab's update_once, rounds of
20, median round); lunarlab's line also gives that update's GFLOP/s (the
multiply-adds of its matrix products from the layer sizes, see the example)
and its share of the threads' FMA peak measured on this CPU.

Every run starts from a fresh agent and plays --steps env steps; the time is
the whole training loop (env, actions, replay, updates). Each row uses the
same thread count on both sides: torch.set_num_threads(n), and lunarlab's
set_threads(n) (the same bits on either). The comparison is repeated
--repeats times, the two sides interleaved; the median is printed.

    python3 bench/train_vs_sb3.py                  # creates .venv-sb3 on first use
    python3 bench/train_vs_sb3.py --steps 20000 --threads 1 --agents dqn
    python3 bench/train_vs_sb3.py --agents sac,td3 --steps 5000
"""

import argparse
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

from _machine import cpu
from _venvs import reexec_in

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv-sb3"
REQUIREMENTS = Path(__file__).resolve().parent / "requirements-sb3.txt"
AGENTS = ("dqn", "sac", "td3")
# Env steps per run when --steps is not given: an SAC or TD3 step costs one
# update of batch 256, about 100 times the matrix work of a DQN step.
DEFAULT_STEPS = {"dqn": 30_000, "sac": 5_000, "td3": 5_000}
# Each agent's lunarlab side: (cargo package, example name).
EXAMPLES = {"dqn": ("lunarlab-dqn", "bench_train"), "sac": ("lunarlab-ac", "bench_train_ac"),
            "td3": ("lunarlab-ac", "bench_train_ac")}
UPDATES, ROUND = 200, 20  # updates timed alone after a continuous run, in rounds of ROUND


def ensure_venv():
    """Re-runs this script inside its virtualenv, creating it if needed."""
    reexec_in(VENV, REQUIREMENTS, "Stable-Baselines3")


def sb3_dqn(steps: int, threads: int, seed: int) -> dict:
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
    return {"steps_per_s": steps / (time.perf_counter() - started)}


def sb3_continuous(algo: str, steps: int, threads: int, seed: int) -> dict:
    """SB3's SAC or TD3 with its defaults (TD3 with action noise 0.1):
    training steps/s, then µs per update timed alone (median round)."""
    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3 import SAC, TD3
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(threads)
    shared = dict(learning_starts=100, batch_size=256, buffer_size=1_000_000, tau=0.005, gamma=0.99,
                  train_freq=1, gradient_steps=1, seed=seed, device="cpu", verbose=0)
    env = gym.make("LunarLanderContinuous-v3")
    if algo == "sac":
        model = SAC("MlpPolicy", env, learning_rate=3e-4, ent_coef="auto", policy_kwargs={"net_arch": [256, 256]},
                    **shared)
    else:
        noise = NormalActionNoise(np.zeros(2), np.full(2, 0.1))
        model = TD3("MlpPolicy", env, learning_rate=1e-3, action_noise=noise, policy_delay=2,
                    policy_kwargs={"net_arch": [400, 300]}, **shared)
    started = time.perf_counter()
    model.learn(total_timesteps=steps)
    rate = steps / (time.perf_counter() - started)
    rounds = []
    for _ in range(UPDATES // ROUND):
        t = time.perf_counter()
        model.train(gradient_steps=ROUND, batch_size=256)
        rounds.append((time.perf_counter() - t) * 1e6 / ROUND)
    return {"steps_per_s": rate, "update_us": statistics.median(rounds)}


def build_rust(agents: list[str]) -> dict[str, Path]:
    """Builds each agent's example (before any timing) and returns its binary."""
    examples = {EXAMPLES[a] for a in agents}
    cmd = ["cargo", "build", "--quiet", "--release"]
    for package in sorted({p for p, _ in examples}):
        cmd += ["-p", package]
    for name in sorted({e for _, e in examples}):
        cmd += ["--example", name]
    subprocess.run(cmd, cwd=ROOT, check=True)
    target = ROOT / os.environ.get("CARGO_TARGET_DIR", "target")  # an absolute one replaces ROOT
    return {a: target / "release" / "examples" / EXAMPLES[a][1] for a in agents}


def lunarlab_run(binary: Path, agent: str, steps: int, threads: int, seed: int) -> dict:
    """The example's JSON line (steps_per_s and path; for sac and td3 also
    update_us, gflops, fraction_of_peak)."""
    cmd = [str(binary), "--steps", str(steps), "--threads", str(threads), "--seed", str(seed)]
    if agent != "dqn":
        cmd += ["--algo", agent, "--updates", str(UPDATES)]
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def median_of(rows: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int,
                        help="env steps per training run [default: 30,000 for dqn, 5,000 for sac and td3]")
    parser.add_argument("--agents", default=",".join(AGENTS), help="agents to compare, e.g. dqn or sac,td3")
    parser.add_argument("--threads", default="1,2", help="thread counts to compare, e.g. 1 or 1,2")
    parser.add_argument("--repeats", type=int, default=2, help="interleaved repeats of the whole comparison")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    agents = args.agents.split(",")
    if unknown := set(agents) - set(AGENTS):
        parser.error(f"unknown agents {sorted(unknown)}; choose from {', '.join(AGENTS)}")
    ensure_venv()
    import stable_baselines3
    import torch

    thread_counts = [int(t) for t in args.threads.split(",")]
    steps = {a: args.steps or DEFAULT_STEPS[a] for a in agents}
    binaries = build_rust(agents)
    runs = {(a, t): ([], []) for a in agents for t in thread_counts}
    for _ in range(args.repeats):
        for agent in agents:
            for threads in thread_counts:
                ours = lunarlab_run(binaries[agent], agent, steps[agent], threads, args.seed)
                theirs = (sb3_dqn(steps[agent], threads, args.seed) if agent == "dqn"
                          else sb3_continuous(agent, steps[agent], threads, args.seed))
                runs[agent, threads][0].append(ours)
                runs[agent, threads][1].append(theirs)

    name = cpu()[0]
    path = ",".join(sorted({r["path"] for ours, _ in runs.values() for r in ours}))
    peaks = [r["peak_gflops"] for ours, _ in runs.values() for r in ours if "peak_gflops" in r]
    print(f"{name}, lunarlab kernel path {path} (LUNARLAB_KERNELS forces one)"
          + (f"; one core's FMA peak {statistics.median(peaks):.0f} GFLOP/s (measured)" if peaks else ""))
    print(f"Stable-Baselines3 {stable_baselines3.__version__}, torch {torch.__version__}, cpu;"
          f" median of {args.repeats} interleaved repeats; from scratch, env steps: "
          + ", ".join(f"{a} {steps[a]}" for a in agents))
    if "dqn" in agents:
        print("dqn: the paper's hyperparameters (SB3's epsilon linear in steps, lunarlab's 0.995 per episode)")
    if set(agents) - {"dqn"}:
        print(f"sac, td3: SB3's defaults (td3 with action noise 0.1); update: {UPDATES} updates timed alone"
              " after the run, µs each; GFLOP/s and of peak: lunarlab's update, against the threads' FMA peak")
    print(f"{'agent':>6}{'threads':>8}{'lunarlab steps/s':>18}{'SB3 steps/s':>13}{'ratio':>8}"
          f"{'lunarlab update':>17}{'SB3 update':>12}{'ratio':>8}{'GFLOP/s':>9}{'of peak':>9}")
    table = []
    for (agent, threads), (ours, theirs) in runs.items():
        row = {"agent": agent, "threads": threads, "steps": steps[agent],
               "lunarlab_steps_per_s": median_of(ours, "steps_per_s"),
               "sb3_steps_per_s": median_of(theirs, "steps_per_s")}
        row["ratio"] = row["lunarlab_steps_per_s"] / row["sb3_steps_per_s"]
        line = (f"{agent:>6}{threads:>8}{row['lunarlab_steps_per_s']:>18.0f}{row['sb3_steps_per_s']:>13.0f}"
                f"{row['ratio']:>7.1f}x")
        if agent != "dqn":
            row.update(lunarlab_update_us=median_of(ours, "update_us"),
                       sb3_update_us=median_of(theirs, "update_us"),
                       update_gflops=median_of(ours, "gflops"),
                       fraction_of_peak=median_of(ours, "fraction_of_peak"))
            row["update_ratio"] = row["sb3_update_us"] / row["lunarlab_update_us"]
            line += (f"{row['lunarlab_update_us']:>14.0f} µs{row['sb3_update_us']:>9.0f} µs{row['update_ratio']:>7.1f}x"
                     f"{row['update_gflops']:>9.1f}{row['fraction_of_peak']:>9.0%}")
        print(line)
        table.append({k: round(v, 3) if isinstance(v, float) else v for k, v in row.items()})
    if args.json:
        args.json.write_text(json.dumps({"cpu": name, "path": path, "sb3": stable_baselines3.__version__,
                                         "torch": torch.__version__, "repeats": args.repeats,
                                         "peak_gflops": statistics.median(peaks) if peaks else None,
                                         "rows": table}, indent=2) + "\n")


if __name__ == "__main__":
    main()
