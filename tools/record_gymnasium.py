#!/usr/bin/env python3
"""Record ground-truth LunarLander-v3 episodes from the real gymnasium.

Run with any Python 3.11: the script creates a virtualenv (default `.venv-gym`
at the repo root), installs tools/requirements-gymnasium.txt into it, re-executes
itself there and writes into fixtures/gymnasium/:

  episodes.jsonl.gz     gzip'd JSON lines, one episode per line (format below)
  heuristic_0_999.json  gymnasium's heuristic pilot on seeds 0..999, default config,
                        discrete and continuous: per-seed returns/lengths/engine use
                        plus summary statistics
  meta.json             package and Python versions, counts, file checksums

Episode line keys: id, policy, seed, continuous, gravity, enable_wind, wind_power,
turbulence_power, max_episode_steps, actions, obs (len(actions) + 1 entries; obs[0]
is what reset(seed=seed) returned), rewards, terminated, truncated,
first_contact_step, outcome. Observations are float32 values written as Python
floats, so they parse back bit-exactly; continuous actions are the float32 values
passed to step(). Output is deterministic: re-running gives identical files.

Policies: heuristic (gymnasium's own), random (numpy Generator seeded with
seed + 1_000_000, independent of the env), noop, hover (holds altitude well above
the pad until the time limit) and drift (holds altitude while tilted, so it flies
off the side of the screen).
"""

from __future__ import annotations

import argparse
import gzip
import hashlib
import io
import json
import os
import platform
import subprocess
import sys
from collections import Counter
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
REQUIREMENTS = REPO_ROOT / "tools" / "requirements-gymnasium.txt"
DEFAULT_VENV = REPO_ROOT / ".venv-gym"
DEFAULT_OUT_DIR = REPO_ROOT / "fixtures" / "gymnasium"

ENV_ID = "LunarLander-v3"
OUTCOMES = ("landed", "crashed", "out_of_bounds", "truncated")

# Episode i of every policy cycles through these; see episode_config().
GRAVITIES = (-10.0, -3.0, -6.0, -11.9)
# (enable_wind, wind_power, turbulence_power); the no-wind entry keeps gymnasium's defaults.
WIND_CONFIGS = ((False, 15.0, 1.5), (True, 5.0, 0.5), (True, 15.0, 1.5), (True, 20.0, 2.0))

# (policy, first seed, max_episode_steps of each episode). Hover episodes last until
# the time limit, so only ten use the full 1000 steps (they dominate the file size);
# the rest exercise shorter TimeLimit settings.
EPISODE_PLAN = (
    ("heuristic", 0, (1000,) * 40),
    ("random", 1000, (1000,) * 30),
    ("noop", 2000, (1000,) * 16),
    ("hover", 3000, (1000,) * 10 + (200, 300, 500) * 2),
    ("drift", 4000, (1000,) * 24),
)

# Requirements on the recorded mix, checked after recording.
MIN_EPISODES = 120
MIN_PER_OUTCOME = 8
MIN_PER_POLICY = 15
MAX_EPISODES_BYTES = 10 * 1024 * 1024

# Height (observation units, obs[1]) that hover and drift hold: about 4 m above the pad.
HOLD_ALTITUDE = 0.6
# Body angle (rad) that drift holds, so the main engine pushes it sideways.
DRIFT_TILT = 0.3

HEURISTIC_SEEDS = range(1000)
# From gymnasium 1.4.0 / box2d 2.3.10 (shared notes): discrete heuristic pilot.
EXPECTED_SEED0 = (297.3531, 152)
EXPECTED_MEAN_0_99 = 252.83


def run_in_venv(venv_dir: Path, script: Path, argv: list[str]) -> None:
    """Return if this interpreter already runs in venv_dir; otherwise create the venv
    (if missing), install the pinned requirements (when they changed since the last
    install) and exec `script argv` with the venv's Python. Also used by
    bench/compare_gymnasium.py."""
    venv_dir = venv_dir.resolve()
    if Path(sys.prefix).resolve() == venv_dir:
        return
    python = venv_dir / "bin" / "python"
    if not python.exists():
        print(f"creating virtualenv {venv_dir}", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", str(venv_dir)], check=True)
    stamp = venv_dir / ".requirements.sha256"
    wanted = hashlib.sha256(REQUIREMENTS.read_bytes()).hexdigest()
    if not stamp.exists() or stamp.read_text().strip() != wanted:
        print(f"installing {REQUIREMENTS.relative_to(REPO_ROOT)} into {venv_dir}", file=sys.stderr)
        subprocess.run(
            [str(python), "-m", "pip", "install", "-q", "-r", str(REQUIREMENTS)], check=True
        )
        stamp.write_text(wanted + "\n")
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(python, [str(python), str(script), *argv])


def package_versions() -> dict[str, str]:
    from importlib.metadata import version

    return {
        "gymnasium": version("gymnasium"),
        "box2d": version("box2d"),
        "numpy": version("numpy"),
        "pygame-ce": version("pygame-ce"),
        "python": platform.python_version(),
    }


# --------------------------------------------------------------------------- policies


def hold_attitude_and_altitude(obs, continuous, angle_target, altitude_target=HOLD_ALTITUDE):
    """Gymnasium's heuristic control law without its landing logic: steer the body
    angle to angle_target and the height obs[1] to altitude_target."""
    import numpy as np

    angle_todo = (angle_target - obs[4]) * 0.5 - obs[5] * 1.0
    hover_todo = (altitude_target - obs[1]) * 0.5 - obs[3] * 0.5
    if continuous:
        return np.clip([hover_todo * 20 - 1, -angle_todo * 20], -1, 1)
    if hover_todo > abs(angle_todo) and hover_todo > 0.05:
        return 2
    if angle_todo < -0.05:
        return 3
    if angle_todo > 0.05:
        return 1
    return 0


def make_policy(name, env, seed, continuous):
    """Return a function obs -> action (int, or a length-2 float array if continuous)."""
    import numpy as np
    from gymnasium.envs.box2d.lunar_lander import heuristic

    if name == "heuristic":
        return lambda obs: heuristic(env.unwrapped, obs)
    if name == "random":
        rng = np.random.default_rng(seed + 1_000_000)
        if continuous:
            return lambda obs: rng.uniform(-1.0, 1.0, size=2)
        return lambda obs: int(rng.integers(0, 4))
    if name == "noop":
        return lambda obs: np.zeros(2) if continuous else 0
    if name == "hover":
        # The heuristic's own angle target keeps the lander centred over the pad.
        return lambda obs: hold_attitude_and_altitude(
            obs, continuous, float(np.clip(obs[0] * 0.5 + obs[2] * 1.0, -0.4, 0.4))
        )
    if name == "drift":
        # Switch direction every two seeds, so both action modes fly both ways.
        tilt = DRIFT_TILT if (seed // 2) % 2 == 0 else -DRIFT_TILT
        return lambda obs: hold_attitude_and_altitude(obs, continuous, tilt)
    raise ValueError(f"unknown policy {name!r}")


def to_step_action(action, continuous):
    """The action to pass to env.step() and its JSON form (the same values)."""
    import numpy as np

    if continuous:
        array = np.asarray(action, dtype=np.float32)
        return array, [float(x) for x in array]
    return int(action), int(action)


# --------------------------------------------------------------------------- episodes


def episode_config(index):
    """Action mode, gravity and wind of a policy's episode `index`: the first 32
    episodes cover every (continuous, gravity, wind) combination exactly once."""
    continuous = index % 2 == 1
    gravity = GRAVITIES[(index // 2) % len(GRAVITIES)]
    wind = WIND_CONFIGS[(index // 2 + index // 8) % len(WIND_CONFIGS)]
    return continuous, gravity, wind


def classify(terminated, reward, obs, lander_awake):
    if not terminated:
        return "truncated"
    if reward == 100:
        assert not lander_awake, "+100 reward without the lander asleep"
        return "landed"
    if reward == -100:
        return "out_of_bounds" if abs(obs[0]) >= 1 else "crashed"
    raise RuntimeError(f"terminated with unexpected reward {reward!r}")


def record_episode(policy, index, seed, max_episode_steps):
    import gymnasium as gym

    continuous, gravity, (enable_wind, wind_power, turbulence_power) = episode_config(index)
    env = gym.make(
        ENV_ID,
        continuous=continuous,
        gravity=gravity,
        enable_wind=enable_wind,
        wind_power=wind_power,
        turbulence_power=turbulence_power,
        max_episode_steps=max_episode_steps,
    )
    lander = env.unwrapped
    act = make_policy(policy, env, seed, continuous)
    obs, _ = env.reset(seed=seed)
    record = {
        "id": f"{policy}-{index:03d}",
        "policy": policy,
        "seed": seed,
        "continuous": continuous,
        "gravity": gravity,
        "enable_wind": enable_wind,
        "wind_power": wind_power,
        "turbulence_power": turbulence_power,
        "max_episode_steps": max_episode_steps,
        "actions": [],
        "obs": [[float(x) for x in obs]],
        "rewards": [],
        "terminated": [],
        "truncated": [],
        "first_contact_step": None,
    }
    while True:
        step_action, json_action = to_step_action(act(obs), continuous)
        obs, reward, terminated, truncated, _ = env.step(step_action)
        record["actions"].append(json_action)
        record["obs"].append([float(x) for x in obs])
        record["rewards"].append(float(reward))
        record["terminated"].append(bool(terminated))
        record["truncated"].append(bool(truncated))
        touched = lander.game_over or any(leg.ground_contact for leg in lander.legs)
        if touched and record["first_contact_step"] is None:
            record["first_contact_step"] = len(record["actions"])
        if terminated or truncated:
            break
    record["outcome"] = classify(terminated, reward, obs, lander.lander.awake)
    env.close()
    return record


def gzip_bytes(data: bytes) -> bytes:
    # mtime=0 and an empty file name keep the gzip header identical across runs.
    buffer = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buffer, compresslevel=9, mtime=0) as gz:
        gz.write(data)
    return buffer.getvalue()


def write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def record_episodes(path: Path):
    """Record EPISODE_PLAN to `path`; return the counts {policy: Counter(outcome)}
    and the total number of steps."""
    lines = []
    counts = {}
    steps = 0
    for policy, first_seed, limits in EPISODE_PLAN:
        counts[policy] = Counter()
        for index, max_episode_steps in enumerate(limits):
            record = record_episode(policy, index, first_seed + index, max_episode_steps)
            counts[policy][record["outcome"]] += 1
            steps += len(record["actions"])
            lines.append(json.dumps(record, separators=(",", ":"), allow_nan=False))
        print(f"  {policy}: {len(limits)} episodes", file=sys.stderr)
    write_bytes(path, gzip_bytes(("\n".join(lines) + "\n").encode()))
    return counts, steps


def print_counts(counts):
    width = max(len(p) for p in counts) + 2
    header = "policy".ljust(width) + "".join(o.rjust(15) for o in OUTCOMES) + "total".rjust(8)
    print(header)
    print("-" * len(header))
    for policy, c in counts.items():
        cells = "".join(str(c[o]).rjust(15) for o in OUTCOMES)
        print(policy.ljust(width) + cells + str(sum(c.values())).rjust(8))
    totals = Counter()
    for c in counts.values():
        totals.update(c)
    cells = "".join(str(totals[o]).rjust(15) for o in OUTCOMES)
    print("total".ljust(width) + cells + str(sum(totals.values())).rjust(8))
    return totals


def mix_problems(counts, totals, size):
    problems = []
    if sum(totals.values()) < MIN_EPISODES:
        problems.append(f"only {sum(totals.values())} episodes (want >= {MIN_EPISODES})")
    problems += [
        f"outcome {o}: {totals[o]} episodes (want >= {MIN_PER_OUTCOME})"
        for o in OUTCOMES
        if totals[o] < MIN_PER_OUTCOME
    ]
    problems += [
        f"policy {p}: {sum(c.values())} episodes (want >= {MIN_PER_POLICY})"
        for p, c in counts.items()
        if sum(c.values()) < MIN_PER_POLICY
    ]
    if size > MAX_EPISODES_BYTES:
        problems.append(f"episodes file is {size} bytes (want <= {MAX_EPISODES_BYTES})")
    return problems


# --------------------------------------------------------------------------- heuristic


def run_heuristic(continuous):
    """Gymnasium's heuristic pilot closed-loop on HEURISTIC_SEEDS in the default config.
    Continuous actions are cast to float32 before step(), as in episodes.jsonl.gz."""
    import gymnasium as gym
    from gymnasium.envs.box2d.lunar_lander import heuristic

    env = gym.make(ENV_ID, continuous=continuous)
    out = {k: [] for k in ("returns", "lengths", "engine_steps", "main_engine_steps", "side_engine_steps")}
    for seed in HEURISTIC_SEEDS:
        obs, _ = env.reset(seed=seed)
        total, length, engine, main, side = 0.0, 0, 0, 0, 0
        while True:
            action, _ = to_step_action(heuristic(env.unwrapped, obs), continuous)
            # Engine firing rules of LunarLander.step().
            if continuous:
                main_on, side_on = bool(action[0] > 0), bool(abs(action[1]) > 0.5)
            else:
                main_on, side_on = action == 2, action in (1, 3)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            length += 1
            main += main_on
            side += side_on
            engine += main_on or side_on
            if terminated or truncated:
                break
        for key, value in zip(out, (total, length, engine, main, side)):
            out[key].append(value)
    env.close()
    return out


def summarize(run, count):
    """Statistics over the first `count` seeds (std is the population std, ddof=0)."""
    import numpy as np

    returns = np.asarray(run["returns"][:count])
    return {
        "episodes": count,
        "mean_return": float(returns.mean()),
        "std_return": float(returns.std()),
        "success_rate": float((returns > 200).mean()),
        "mean_length": float(np.mean(run["lengths"][:count])),
        "mean_engine_steps": float(np.mean(run["engine_steps"][:count])),
        "mean_main_engine_steps": float(np.mean(run["main_engine_steps"][:count])),
        "mean_side_engine_steps": float(np.mean(run["side_engine_steps"][:count])),
    }


def record_heuristic(path: Path, versions):
    """Write heuristic_0_999.json; return the discrete-mode check failures."""
    doc = {
        "gymnasium_version": versions["gymnasium"],
        "box2d_version": versions["box2d"],
        "numpy_version": versions["numpy"],
        "python_version": versions["python"],
        "env_id": ENV_ID,
        "seeds": [HEURISTIC_SEEDS.start, HEURISTIC_SEEDS.stop - 1],
        "notes": (
            "gymnasium.envs.box2d.lunar_lander.heuristic, closed loop, default config. "
            "Continuous actions are cast to float32 before step(). engine_steps counts "
            "steps where any engine fired (discrete: action != 0; continuous: a0 > 0 or "
            "|a1| > 0.5). success = return > 200. std is the population std (ddof=0)."
        ),
    }
    for mode, continuous in (("discrete", False), ("continuous", True)):
        run = run_heuristic(continuous)
        summary = {
            f"seeds_0_{n - 1}": summarize(run, n) for n in (len(HEURISTIC_SEEDS), 100)
        }
        doc[mode] = {"summary": summary, **run}
    write_bytes(path, (json.dumps(doc, indent=1, allow_nan=False) + "\n").encode())

    discrete = doc["discrete"]
    problems = []
    seed0 = (discrete["returns"][0], discrete["lengths"][0])
    if abs(seed0[0] - EXPECTED_SEED0[0]) > 5e-5 or seed0[1] != EXPECTED_SEED0[1]:
        problems.append(f"discrete seed 0: return {seed0[0]:.4f} in {seed0[1]} steps, expected {EXPECTED_SEED0}")
    mean = discrete["summary"]["seeds_0_99"]["mean_return"]
    if abs(mean - EXPECTED_MEAN_0_99) > 0.005:
        problems.append(f"discrete seeds 0..99: mean return {mean:.4f}, expected {EXPECTED_MEAN_0_99}")
    return doc, problems


def print_heuristic(doc):
    print(f"{'mode':<11}{'seeds':<8}{'mean':>9}{'std':>8}{'success':>9}{'length':>8}{'engine':>8}")
    for mode in ("discrete", "continuous"):
        for key, s in doc[mode]["summary"].items():
            print(
                f"{mode:<11}{key[6:]:<8}{s['mean_return']:>9.2f}{s['std_return']:>8.2f}"
                f"{s['success_rate']:>9.3f}{s['mean_length']:>8.1f}{s['mean_engine_steps']:>8.1f}"
            )


# --------------------------------------------------------------------------- main


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--venv", type=Path, default=DEFAULT_VENV, help="virtualenv to create/use (default: %(default)s)")
    parser.add_argument("--out-dir", type=Path, default=DEFAULT_OUT_DIR, help="output directory (default: %(default)s)")
    args = parser.parse_args()
    run_in_venv(args.venv, Path(__file__).resolve(), sys.argv[1:])

    versions = package_versions()
    out_dir = args.out_dir.resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    episodes_path = out_dir / "episodes.jsonl.gz"
    heuristic_path = out_dir / "heuristic_0_999.json"

    print(f"recording {episodes_path}", file=sys.stderr)
    counts, steps = record_episodes(episodes_path)
    print(f"recording {heuristic_path}", file=sys.stderr)
    heuristic_doc, problems = record_heuristic(heuristic_path, versions)

    meta = {
        "generator": "tools/record_gymnasium.py",
        "versions": versions,
        "episodes_file": {
            "name": episodes_path.name,
            "episodes": sum(sum(c.values()) for c in counts.values()),
            "steps": steps,
            "counts": {p: {o: c[o] for o in OUTCOMES} for p, c in counts.items()},
            "bytes": episodes_path.stat().st_size,
            "sha256": hashlib.sha256(episodes_path.read_bytes()).hexdigest(),
        },
        "heuristic_file": {
            "name": heuristic_path.name,
            "bytes": heuristic_path.stat().st_size,
            "sha256": hashlib.sha256(heuristic_path.read_bytes()).hexdigest(),
        },
    }
    write_bytes(out_dir / "meta.json", (json.dumps(meta, indent=2) + "\n").encode())

    print(f"versions: {json.dumps(versions)}")
    print(f"{episodes_path.name}: {meta['episodes_file']['episodes']} episodes, {steps} steps, "
          f"{meta['episodes_file']['bytes']} bytes")
    totals = print_counts(counts)
    print(f"{heuristic_path.name}: {meta['heuristic_file']['bytes']} bytes")
    print_heuristic(heuristic_doc)

    problems = mix_problems(counts, totals, meta["episodes_file"]["bytes"]) + problems
    for problem in problems:
        print(f"CHECK FAILED: {problem}", file=sys.stderr)
    if problems:
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
