#!/usr/bin/env python3
"""lunarlab's Python environment against gymnasium's and envpool's, in one
run on this machine, with the ratios printed (see bench/README.md).

    python3 bench/python_env.py               # everything, 2 s windows
    python3 bench/python_env.py --seconds 1   # quicker, noisier

Any Python 3.9+ starts it: it creates the virtualenv `.venv-bench` (or
`--venv`), installs gymnasium[box2d] and pytest's pins
(tools/requirements-python-test.txt), envpool (bench/requirements-envpool.txt)
and lunarlab itself (`pip install .`), and re-executes itself there.

Measured, each as the median of 3 timed windows after an untimed warm-up:
* single env: `gymnasium.make(id)` with gymnasium's default wrappers, random
  discrete actions drawn in advance, `reset()` whenever an episode ends:
  steps/s; and `reset()` without a seed, in µs per call;
* vector envs on this machine's cores, random actions drawn in advance, the
  best over their number of copies: lunarlab's `make_vec(...,
  "vector_entry_point")`, gymnasium's async and sync vector envs over
  gymnasium's Box2D env, and envpool (synchronous, batch = all copies, and
  asynchronous, batch = half of them), each on as many threads as cores.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

REPO = Path(__file__).resolve().parent.parent
DEFAULT_VENV = REPO / ".venv-bench"
DEFAULT_JSON_OUT = REPO / "bench" / "results" / "python_env.json"
REPEATS = 3
ACTION_BLOCK = 2000
RESET_BATCH = 100
LUNARLAB_COPIES = (2, 4, 8, 16, 32, 64, 128)
GYM_ASYNC_COPIES = (2, 4, 8)
GYM_SYNC_COPIES = (2, 8, 32)
ENVPOOL_COPIES = (8, 16, 32, 64, 128, 256)


def in_venv(venv: Path) -> bool:
    return Path(sys.prefix).resolve() == venv.resolve()


def prepare_venv(venv: Path) -> None:
    """Creates and fills the virtualenv (lunarlab is reinstalled every time,
    so the figures are for the working tree's code)."""
    python = venv / "bin" / "python"
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = [str(python), "-m", "pip", "install", "--quiet"]
    subprocess.run(pip + ["-r", str(REPO / "tools" / "requirements-python-test.txt")], check=True)
    subprocess.run(pip + ["-r", str(REPO / "bench" / "requirements-envpool.txt")], check=True)
    print("bench: building lunarlab (pip install .)", file=sys.stderr)
    subprocess.run(pip + [str(REPO)], check=True)


def windows(seconds: float, body: Callable[[], int]) -> list[float]:
    """Runs `body` (which returns the env steps it took) for `seconds`,
    REPEATS times after a warm-up, and returns steps/s per window."""
    deadline = time.perf_counter() + min(seconds, 1.0)
    while time.perf_counter() < deadline:
        body()
    rates = []
    for _ in range(REPEATS):
        steps = 0
        started = time.perf_counter()
        while time.perf_counter() - started < seconds:
            steps += body()
        rates.append(steps / (time.perf_counter() - started))
    return rates


def single_env(env_id: str, seconds: float) -> dict[str, Any]:
    import gymnasium as gym
    import numpy as np

    env = gym.make(env_id)
    env.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 4, size=ACTION_BLOCK)

    def block() -> int:
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return ACTION_BLOCK

    steps = windows(seconds, block)
    batches = []
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline or len(batches) < 5:
        started = time.perf_counter()
        for _ in range(RESET_BATCH):
            env.reset()
        batches.append((time.perf_counter() - started) / RESET_BATCH * 1e6)
    return {
        "steps_per_s": statistics.median(steps),
        "steps_per_s_runs": steps,
        "reset_us": statistics.median(batches),
    }


def vector_rate(step: Callable[[Any], Any], num_envs: int, seconds: float) -> list[float]:
    import numpy as np

    actions = np.random.default_rng(0).integers(0, 4, size=(ACTION_BLOCK // 10, num_envs))

    def block() -> int:
        for row in actions:
            step(row)
        return len(actions) * num_envs

    return windows(seconds, block)


def best(results: list[dict[str, Any]]) -> dict[str, Any]:
    return max(results, key=lambda r: r["steps_per_s"])


def lunarlab_vector(seconds: float, cores: int) -> dict[str, Any]:
    import gymnasium as gym

    results = []
    for n in LUNARLAB_COPIES:
        env = gym.make_vec(
            "lunarlab/LunarLander-v3", num_envs=n, vectorization_mode="vector_entry_point",
            num_threads=cores,
        )
        env.reset(seed=0)
        rates = vector_rate(env.step, n, seconds)
        results.append({"num_envs": n, "threads": env.num_threads, "steps_per_s": statistics.median(rates)})
        env.close()
    return {"best": best(results), "all": results}


def gymnasium_vector(mode: str, copies: tuple[int, ...], seconds: float) -> dict[str, Any]:
    import gymnasium as gym

    results = []
    for n in copies:
        env = gym.make_vec("LunarLander-v3", num_envs=n, vectorization_mode=mode)
        env.reset(seed=0)
        rates = vector_rate(env.step, n, seconds)
        results.append({"num_envs": n, "steps_per_s": statistics.median(rates)})
        env.close()
    return {"best": best(results), "all": results}


def envpool_vector(seconds: float, cores: int) -> dict[str, Any]:
    try:
        import envpool
    except ImportError as err:
        return {"error": f"envpool is not installed: {err}"}
    import numpy as np

    results = []
    for n in ENVPOOL_COPIES:
        env = envpool.make_gymnasium("LunarLander-v3", num_envs=n, num_threads=cores, seed=0)
        env.reset()
        rates = vector_rate(env.step, n, seconds)
        results.append({"num_envs": n, "batch_size": n, "steps_per_s": statistics.median(rates)})
        env.close()
        batch = n // 2
        env = envpool.make_gymnasium(
            "LunarLander-v3", num_envs=n, batch_size=batch, num_threads=cores, seed=0
        )
        env.async_reset()
        actions = np.random.default_rng(0).integers(0, 4, size=(ACTION_BLOCK // 10, batch))

        def block() -> int:
            for row in actions:
                info = env.recv()[-1]
                env.send(row, info["env_id"])
            return len(actions) * batch

        rates = windows(seconds, block)
        results.append({"num_envs": n, "batch_size": batch, "steps_per_s": statistics.median(rates)})
        env.close()
    return {"version": envpool.__version__, "best": best(results), "all": results}


def usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    found = {}
    for package in ("lunarlab", "gymnasium", "box2d", "numpy", "envpool"):
        try:
            found[package] = version(package)
        except PackageNotFoundError:
            found[package] = "not installed"
    found["python"] = platform.python_version()
    return found


def measure(seconds: float) -> dict[str, Any]:
    import lunarlab  # noqa: F401  (registers lunarlab/LunarLander-v3)

    cores = usable_cores()
    print(f"bench: {cores} cores, load average {os.getloadavg()}", file=sys.stderr)
    out: dict[str, Any] = {
        "machine": {"cores": cores, "load_average_at_start": os.getloadavg(), "platform": platform.platform()},
        "seconds": seconds,
        "versions": versions(),
    }
    for name, env_id in (("gymnasium", "LunarLander-v3"), ("lunarlab", "lunarlab/LunarLander-v3")):
        print(f"bench: single env, {name}", file=sys.stderr)
        out[f"single_{name}"] = single_env(env_id, seconds)
    print("bench: vector, lunarlab", file=sys.stderr)
    out["vector_lunarlab"] = lunarlab_vector(seconds, cores)
    print("bench: vector, envpool", file=sys.stderr)
    out["vector_envpool"] = envpool_vector(seconds, cores)
    print("bench: vector, gymnasium async", file=sys.stderr)
    out["vector_gymnasium_async"] = gymnasium_vector("async", GYM_ASYNC_COPIES, seconds)
    print("bench: vector, gymnasium sync", file=sys.stderr)
    out["vector_gymnasium_sync"] = gymnasium_vector("sync", GYM_SYNC_COPIES, seconds)
    ours = out["vector_lunarlab"]["best"]["steps_per_s"]
    out["ratios"] = {
        "single_steps": out["single_lunarlab"]["steps_per_s"] / out["single_gymnasium"]["steps_per_s"],
        "reset": out["single_gymnasium"]["reset_us"] / out["single_lunarlab"]["reset_us"],
        "vector_vs_gymnasium_async": ours / out["vector_gymnasium_async"]["best"]["steps_per_s"],
        "vector_vs_gymnasium_sync": ours / out["vector_gymnasium_sync"]["best"]["steps_per_s"],
    }
    if "best" in out["vector_envpool"]:
        out["ratios"]["vector_vs_envpool"] = ours / out["vector_envpool"]["best"]["steps_per_s"]
    return out


def described(entry: dict[str, Any]) -> str:
    best_run = entry["best"]
    batch = best_run.get("batch_size")
    shape = f"{best_run['num_envs']} envs" + (
        f", batch {batch}" if batch is not None and batch != best_run["num_envs"] else ""
    )
    return f"{best_run['steps_per_s']:>10,.0f}  ({shape})"


def print_table(out: dict[str, Any]) -> None:
    ratios = out["ratios"]
    single_g, single_l = out["single_gymnasium"], out["single_lunarlab"]
    print(f"{'metric':<34} {'peer':>28} {'lunarlab':>28} {'ratio':>7}")
    print(f"{'single env, steps/s (gymnasium)':<34} {single_g['steps_per_s']:>28,.0f} "
          f"{single_l['steps_per_s']:>28,.0f} {ratios['single_steps']:>6.2f}x")
    print(f"{'reset(), us (gymnasium)':<34} {single_g['reset_us']:>28.1f} "
          f"{single_l['reset_us']:>28.1f} {ratios['reset']:>6.2f}x")
    ours = described(out["vector_lunarlab"])
    for key, label in (
        ("vector_envpool", "vector, steps/s (envpool)"),
        ("vector_gymnasium_async", "vector, steps/s (gymnasium async)"),
        ("vector_gymnasium_sync", "vector, steps/s (gymnasium sync)"),
    ):
        if "best" not in out[key]:
            print(f"{label:<34} {out[key]['error']}")
            continue
        ratio = ratios[key.replace("vector_", "vector_vs_")]
        print(f"{label:<34} {described(out[key]):>28} {ours:>28} {ratio:>6.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="length of each timed window")
    parser.add_argument("--venv", type=Path, default=DEFAULT_VENV)
    parser.add_argument("--json-out", type=Path, default=DEFAULT_JSON_OUT)
    parser.add_argument("--no-install", action="store_true", help="use the venv as it is")
    args = parser.parse_args()
    if not in_venv(args.venv):
        if not args.no_install:
            prepare_venv(args.venv)
        python = args.venv / "bin" / "python"
        os.execv(str(python), [str(python), __file__, *sys.argv[1:], "--no-install"])
    out = measure(args.seconds)
    args.json_out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.json_out.with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=1) + "\n")
    tmp.replace(args.json_out)
    print_table(out)
    print(f"(full results in {args.json_out})")


if __name__ == "__main__":
    main()
