#!/usr/bin/env python3
"""A lunarlab wheel installs and runs on a machine without Rust or a C compiler.

    python3 tools/test_wheel.py WHEEL [--python PYTHON]

Makes a fresh virtualenv with PYTHON (default: this interpreter), installs
WHEEL into it (its dependencies from PyPI as binary wheels only: nothing is
compiled), then, with a PATH that holds only the venv's bin folder and a folder
of symlinks to `sh` and a few coreutils, checks that no cargo, rustc, gcc, cc,
c++ or cmake is reachable and runs:
gym.make("lunarlab/LunarLander-v3") steps, gymnasium.make_vec and
lunarlab.LunarLanderVectorEnv, a tiny tabular lunarlab.train, and the
`lunarlab` command (`--version`, a tiny `train`).

It runs outside pytest on purpose: it tests a wheel file (the dev wheel
tools/test-python.sh builds, or the release wheel tools/build-wheel.sh
builds), in a venv and a PATH of its own, not the package pytest imports.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

# What `sh -c` and pip may call; everything else is off PATH.
TOOLS = ("sh", "env", "ls", "cat", "uname", "mkdir", "rm")
# None of these may be reachable: the wheel must not need them.
TOOLCHAIN = ("cargo", "rustc", "rustup", "gcc", "cc", "c++", "g++", "clang", "cmake", "ld")

# Runs inside the fresh venv, from an empty folder (so that the checkout's
# python/lunarlab cannot be imported by accident).
CHECKS = textwrap.dedent(
    """
    import json, shutil, subprocess, sys
    from pathlib import Path

    for tool in TOOLCHAIN:
        found = shutil.which(tool)
        assert found is None, f"{tool} is reachable at {found}: the PATH is not toolchain-free"

    import gymnasium as gym
    import numpy as np
    import lunarlab

    where = Path(lunarlab.__file__).resolve()
    assert where.is_relative_to(Path(sys.prefix).resolve()), f"lunarlab imported from {where}"
    print(f"lunarlab {lunarlab.__version__} from {where.parent}")

    env = gym.make("lunarlab/LunarLander-v3")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (8,) and obs.dtype == np.float32
    total = 0.0
    for _ in range(100):
        obs, reward, terminated, truncated, _ = env.step(lunarlab.heuristic_action(obs))
        total += float(reward)
        if terminated or truncated:
            break
    print(f"gym.make: 100 steps or an episode, return {total:.2f}")

    envs = gym.make_vec("lunarlab/LunarLander-v3", num_envs=4,
                        vectorization_mode="vector_entry_point")
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (4, 8)
    for _ in range(20):
        obs, rewards, *_ = envs.step(envs.action_space.sample())
    assert np.isfinite(rewards).all()
    envs.close()
    vec = lunarlab.LunarLanderVectorEnv(num_envs=3, continuous=True)
    obs, _ = vec.reset(seed=1)
    obs, rewards, *_ = vec.step(np.zeros((3, 2), dtype=np.float32))
    assert obs.shape == (3, 8) and rewards.shape == (3,)
    vec.close()
    print("make_vec and LunarLanderVectorEnv: stepped")

    run = lunarlab.train("table1-q-learning", seeds=0, out="runs/api", config={"episodes": 5},
                         eval_episodes=2, progress=False)
    result = json.loads((run.path / "seed-0" / "result.json").read_text())
    print(f"lunarlab.train: {run.path}, result.json keys {sorted(result)[:4]}...")

    lunarlab_cmd = shutil.which("lunarlab")
    assert lunarlab_cmd is not None and Path(lunarlab_cmd).parent == Path(sys.executable).parent
    version = subprocess.run([lunarlab_cmd, "--version"], check=True, capture_output=True,
                             text=True).stdout.strip()
    assert version.startswith("lunarlab "), version
    subprocess.run([lunarlab_cmd, "train", "--preset", "table1-q-learning", "--seeds", "0",
                    "--set", "episodes=5", "--eval-episodes", "2", "--out", "runs/cli"],
                   check=True, capture_output=True)
    assert (Path("runs/cli") / "seed-0" / "result.json").is_file()
    print(f"the lunarlab command: {version!r}, `lunarlab train` wrote runs/cli")
    """
)


def toolless_bin(folder: Path) -> Path:
    """A folder of symlinks to `sh` and the few coreutils in TOOLS."""
    folder.mkdir()
    for tool in TOOLS:
        found = shutil.which(tool)
        if found is None:
            sys.exit(f"test_wheel: {tool} not found on PATH (needed in the toolchain-free PATH)")
        (folder / tool).symlink_to(found)
    return folder


def run(command: list[str], **kwargs: object) -> None:
    """Runs a command, echoing it; a failure exits with its output."""
    shown = " ".join("<the checks>" if "\n" in part else part for part in command)
    print("+", shown, flush=True)
    done = subprocess.run(command, text=True, capture_output=True, **kwargs)  # type: ignore[call-overload]
    if done.stdout:
        print(done.stdout, end="")
    if done.returncode != 0:
        sys.stderr.write(done.stderr)
        sys.exit(f"test_wheel: {shown} failed with status {done.returncode}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("wheel", type=Path, help="the lunarlab .whl to install")
    parser.add_argument("--python", default=sys.executable, help="the interpreter for the venv")
    args = parser.parse_args()
    wheel: Path = args.wheel.resolve()
    if not wheel.is_file() or wheel.suffix != ".whl":
        sys.exit(f"test_wheel: {args.wheel} is not a wheel file")

    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="lunarlab-wheel-") as tmp:
        root = Path(tmp)
        venv = root / "venv"
        # Made with the full PATH (venv only copies or links the interpreter).
        run([args.python, "-m", "venv", str(venv)])
        bin_dir = toolless_bin(root / "bin")
        home = root / "home"
        home.mkdir()
        work = root / "work"
        work.mkdir()
        # Nothing from the caller's environment but pip's settings (index,
        # certificates, cache): no CARGO_*, RUSTUP_*, CC, VIRTUAL_ENV.
        env = {
            "PATH": f"{venv / 'bin'}:{bin_dir}",
            "HOME": str(home),
            "LANG": "C.UTF-8",
        }
        env.update({k: v for k, v in os.environ.items() if k.startswith("PIP_")})
        env.setdefault("PIP_CACHE_DIR", str(Path.home() / ".cache" / "pip"))
        if "SSL_CERT_FILE" in os.environ:
            env["SSL_CERT_FILE"] = os.environ["SSL_CERT_FILE"]
        python = str(venv / "bin" / "python")
        # --only-binary: a dependency that would compile (an sdist) fails instead.
        run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
             "--only-binary=:all:", str(wheel)], env=env, cwd=work)
        code = f"TOOLCHAIN = {TOOLCHAIN!r}\n{CHECKS}"
        run([python, "-c", code], env=env, cwd=work)
    print(f"test_wheel: {wheel.name} works without Rust or a C compiler "
          f"({args.python}, {time.monotonic() - start:.0f} s)")
    print("test_wheel: 1 passed, 0 failed")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
