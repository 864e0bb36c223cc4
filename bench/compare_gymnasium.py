#!/usr/bin/env python3
"""Time gymnasium's LunarLander-v3 and lunarlab's on this machine, in one run, and
print the speed ratios (see bench/README.md).

The gymnasium half runs in the `.venv-gym` virtualenv (created and filled from
tools/requirements-gymnasium.txt on first use; this script re-executes itself there).
The lunarlab half builds and runs `cargo run --release -p lunarlab-env --example
throughput`, which prints one JSON line of its own measurements.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_JSON_OUT = REPO_ROOT / "bench" / "results" / "latest.json"

ENV_ID = "LunarLander-v3"
REPEATS = 3  # timed windows per throughput metric; the median is reported
VECTOR_ENVS = 2  # one worker per core of the reference machine
ACTION_BLOCK = 1000  # random actions are drawn in advance, this many at a time
RESET_BATCH = 100  # reset() calls per timed batch

THROUGHPUT_EXAMPLE = ["-p", "lunarlab-env", "--features", "profile", "--example", "throughput"]
LUNARLAB_KEYS = (
    "single_steps_per_s",
    "reset_us",
    "vector_steps_per_s",
    "vector_envs",
    "threads",
    "world_step_share",
)


def load_recorder():
    """tools/record_gymnasium.py, for its virtualenv handling and pinned versions."""
    path = REPO_ROOT / "tools" / "record_gymnasium.py"
    spec = importlib.util.spec_from_file_location("record_gymnasium", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def machine_info():
    cpu = platform.processor() or "unknown"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "usable_cores": len(os.sched_getaffinity(0)),
        "load_average_at_start": [round(x, 2) for x in os.getloadavg()],
        "platform": platform.platform(),
        "python": platform.python_version(),
    }


# --------------------------------------------------------------------------- gymnasium


def timed_windows(step_block, seconds):
    """Call step_block() (which returns how many env steps it took) until `seconds`
    have passed, REPEATS times; return the steps/s of each window."""
    step_block()  # warm-up, untimed
    rates = []
    for _ in range(REPEATS):
        steps = 0
        start = time.perf_counter()
        deadline = start + seconds
        while True:
            steps += step_block()
            now = time.perf_counter()
            if now >= deadline:
                break
        rates.append(steps / (now - start))
    return rates


def bench_single(seconds, rng):
    """One env from gymnasium.make (with its default wrappers), random discrete
    actions, reset() whenever an episode ends."""
    import gymnasium as gym

    env = gym.make(ENV_ID)
    env.reset(seed=0)

    def block():
        for action in rng.integers(0, 4, size=ACTION_BLOCK).tolist():
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return ACTION_BLOCK

    rates = timed_windows(block, seconds)
    env.close()
    return rates


def bench_reset(seconds):
    """µs per reset() (no seed, so the env's generator is not re-created), one value
    per batch of RESET_BATCH calls, batches for `seconds` in total."""
    import gymnasium as gym

    env = gym.make(ENV_ID)
    env.reset(seed=0)
    per_call = []
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline:
        start = time.perf_counter()
        for _ in range(RESET_BATCH):
            env.reset()
        per_call.append((time.perf_counter() - start) / RESET_BATCH * 1e6)
    env.close()
    return per_call


def bench_vector(mode, seconds, rng):
    """gymnasium.make_vec with VECTOR_ENVS envs (its own auto-reset), random discrete
    actions; counts env steps = VECTOR_ENVS x vector steps."""
    import gymnasium as gym

    envs = gym.make_vec(ENV_ID, num_envs=VECTOR_ENVS, vectorization_mode=mode)
    envs.reset(seed=0)
    vector_steps = ACTION_BLOCK // VECTOR_ENVS

    def block():
        for actions in rng.integers(0, 4, size=(vector_steps, VECTOR_ENVS)):
            envs.step(actions)
        return vector_steps * VECTOR_ENVS

    rates = timed_windows(block, seconds)
    envs.close()
    return rates


def bench_gymnasium(seconds, versions):
    import numpy as np

    rng = np.random.default_rng(0)
    results = {"versions": versions}
    print(f"gymnasium: single env ({REPEATS} x {seconds:g} s)", file=sys.stderr)
    rates = bench_single(seconds, rng)
    results["single_steps_per_s"] = statistics.median(rates)
    results["single_steps_per_s_runs"] = rates
    print(f"gymnasium: reset ({seconds:g} s)", file=sys.stderr)
    per_call = bench_reset(seconds)
    results["reset_us"] = statistics.median(per_call)
    results["reset_batches"] = len(per_call)
    for mode in ("async", "sync"):
        print(f"gymnasium: {mode} vector env ({REPEATS} x {seconds:g} s)", file=sys.stderr)
        rates = bench_vector(mode, seconds, rng)
        results[f"vector_{mode}_steps_per_s"] = statistics.median(rates)
        results[f"vector_{mode}_steps_per_s_runs"] = rates
    results["vector_envs"] = VECTOR_ENVS
    return results


# --------------------------------------------------------------------------- lunarlab


def cargo(args, what, cwd=REPO_ROOT, target_dir=None):
    """Run cargo in ``cwd`` (the repo root); exit with a clear message if it fails."""
    command = ["cargo", *args]
    env = dict(os.environ, **({"CARGO_TARGET_DIR": str(target_dir)} if target_dir else {}))
    result = subprocess.run(command, cwd=cwd, capture_output=True, text=True, env=env)
    if result.returncode != 0:
        tail = "\n".join(result.stderr.strip().splitlines()[-15:])
        sys.exit(
            f"error: {what} failed: `{' '.join(command)}` exited with {result.returncode}\n"
            f"{tail}\n"
            "(If lunarlab's throughput example does not exist yet, use --skip-lunarlab.)"
        )
    return result.stdout


BASELINE_DIR = REPO_ROOT / "target" / "bench-baseline"


def build_lunarlab(rev=None):
    """Builds the throughput example of this checkout, or of commit ``rev``
    (checked out in target/bench-baseline/src, built in its own target
    folder); returns (cwd, target_dir) for bench_lunarlab."""
    if rev is None:
        print("lunarlab: building the throughput example", file=sys.stderr)
        cargo(["build", "--release", *THROUGHPUT_EXAMPLE], "building lunarlab")
        return REPO_ROOT, None
    src, target = BASELINE_DIR / "src", BASELINE_DIR / "target"
    resolved = subprocess.run(["git", "rev-parse", "--verify", f"{rev}^{{commit}}"], cwd=REPO_ROOT,
                              capture_output=True, text=True)
    if resolved.returncode != 0:
        sys.exit(f"error: --baseline {rev}: not a commit of this repository")
    commit = resolved.stdout.strip()
    print(f"lunarlab: building the throughput example of {rev} ({commit[:12]}) in {src}", file=sys.stderr)
    if not src.exists():
        subprocess.run(["git", "worktree", "add", "--detach", str(src), commit], cwd=REPO_ROOT, check=True,
                       capture_output=True)
    subprocess.run(["git", "checkout", "--detach", "-q", commit], cwd=src, check=True)
    cargo(["build", "--release", *THROUGHPUT_EXAMPLE], f"building {rev}", cwd=src, target_dir=target)
    return src, target


def bench_lunarlab(seconds, build=(REPO_ROOT, None)):
    cwd, target_dir = build
    print(f"lunarlab: running the throughput example of {cwd} (--seconds {seconds:g})", file=sys.stderr)
    stdout = cargo(
        ["run", "--release", "-q", *THROUGHPUT_EXAMPLE, "--", "--seconds", f"{seconds:g}"],
        "running lunarlab", cwd=cwd, target_dir=target_dir,
    )
    lines = [line for line in stdout.splitlines() if line.strip()]
    try:
        results = json.loads(lines[-1])
        missing = [key for key in LUNARLAB_KEYS if key not in results]
    except (IndexError, json.JSONDecodeError):
        sys.exit(f"error: the throughput example printed no JSON line; stdout was:\n{stdout}")
    if missing:
        sys.exit(f"error: the throughput example's JSON lacks {missing}: {lines[-1]}")
    return results


BASELINE_ROUNDS = 5  # alternating runs of this checkout and --baseline


def against_baseline(seconds, build, baseline_build):
    """This checkout's and the baseline's throughput, run alternately
    ``BASELINE_ROUNDS`` times each so that drift in the machine's speed falls
    on both; returns this checkout's medians and the baseline's, with the
    ratios this / baseline (> 1: this checkout is faster)."""
    runs = {"new": [], "old": []}
    for _ in range(BASELINE_ROUNDS):
        runs["new"].append(bench_lunarlab(seconds, build))
        runs["old"].append(bench_lunarlab(seconds, baseline_build))

    def medians(results):
        return {key: statistics.median(r[key] for r in results) for key in results[0]}

    new, old = medians(runs["new"]), medians(runs["old"])
    baseline = {
        "lunarlab": old,
        "ratios": {
            "single_steps_per_s": new["single_steps_per_s"] / old["single_steps_per_s"],
            "reset": old["reset_us"] / new["reset_us"],
            "vector_steps_per_s": new["vector_steps_per_s"] / old["vector_steps_per_s"],
        },
    }
    return new, baseline


# --------------------------------------------------------------------------- report


def ratios(gym_results, lunar_results):
    """Speed of lunarlab relative to gymnasium (> 1: lunarlab is faster)."""
    return {
        "single_steps_per_s": lunar_results["single_steps_per_s"] / gym_results["single_steps_per_s"],
        "reset": gym_results["reset_us"] / lunar_results["reset_us"],
        "vector_steps_per_s": lunar_results["vector_steps_per_s"] / gym_results["vector_async_steps_per_s"],
    }


def print_table(machine, gym_results, lunar_results, ratio):
    def cell(results, key, fmt):
        return format(results[key], fmt) if results is not None else "-"

    lunar_vector = "vector env"
    if lunar_results is not None:
        lunar_vector += f" (lunarlab: {lunar_results['vector_envs']} envs, {lunar_results['threads']} threads)"
    rows = [
        ("single env, random actions, steps/s", cell(gym_results, "single_steps_per_s", ",.0f"),
         cell(lunar_results, "single_steps_per_s", ",.0f"), "single_steps_per_s"),
        ("reset(), us per call", cell(gym_results, "reset_us", ".1f"),
         cell(lunar_results, "reset_us", ".2f"), "reset"),
        (f"{lunar_vector}, steps/s [gymnasium: async, {VECTOR_ENVS} workers]",
         cell(gym_results, "vector_async_steps_per_s", ",.0f"),
         cell(lunar_results, "vector_steps_per_s", ",.0f"), "vector_steps_per_s"),
        (f"gymnasium sync vector env, {VECTOR_ENVS} envs, steps/s (reference)",
         cell(gym_results, "vector_sync_steps_per_s", ",.0f"), "-", None),
    ]
    if lunar_results is not None:
        scaling = lunar_results["vector_steps_per_s"] / lunar_results["single_steps_per_s"]
        overhead = 100.0 * (1.0 - lunar_results["world_step_share"])
        rows += [
            (f"lunarlab vector env / single env ({lunar_results['threads']} threads)", "-", f"{scaling:.2f}x", None),
            ("lunarlab time outside Box2D's world.Step, %", "-", f"{overhead:.1f}", None),
        ]
    print(f"machine: {machine['cpu']}, {machine['cores']} cores "
          f"(load average at start {machine['load_average_at_start'][0]})")
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    widths = [max(w, len(h)) for w, h in zip(widths, ("metric", "gymnasium", "lunarlab"))]
    print(f"{'metric':<{widths[0]}} | {'gymnasium':>{widths[1]}} | {'lunarlab':>{widths[2]}} | ratio")
    print("-" * (sum(widths) + 15))
    for metric, gym_cell, lunar_cell, ratio_key in rows:
        ratio_cell = f"{ratio[ratio_key]:.2f}x" if ratio and ratio_key else "-"
        print(f"{metric:<{widths[0]}} | {gym_cell:>{widths[1]}} | {lunar_cell:>{widths[2]}} | {ratio_cell}")
    print("ratio = lunarlab speed / gymnasium speed (reset: gymnasium us / lunarlab us)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=5.0,
                        help="length of each timed window (default: %(default)s)")
    parser.add_argument("--skip-lunarlab", action="store_true", help="time gymnasium only")
    parser.add_argument("--skip-gymnasium", action="store_true", help="time lunarlab only")
    parser.add_argument("--json-out", type=Path, default=DEFAULT_JSON_OUT,
                        help="where to write the results as JSON (default: %(default)s)")
    parser.add_argument("--baseline", metavar="REV",
                        help="also build commit REV's lunarlab and time it in the same run, alternating "
                             f"with this checkout's {BASELINE_ROUNDS} times; prints this / REV")
    parser.add_argument("--venv", type=Path, default=REPO_ROOT / ".venv-gym",
                        help="virtualenv for gymnasium (default: %(default)s)")
    args = parser.parse_args()
    if args.skip_lunarlab and args.skip_gymnasium:
        parser.error("nothing to do with both --skip-lunarlab and --skip-gymnasium")

    versions = None
    if not args.skip_gymnasium:
        recorder = load_recorder()
        recorder.run_in_venv(args.venv, Path(__file__).resolve(), sys.argv[1:])
        versions = recorder.package_versions()

    machine = machine_info()
    # Build before any timing so that compiling does not compete with the measurements.
    if args.baseline and args.skip_lunarlab:
        parser.error("--baseline times lunarlab; drop --skip-lunarlab")
    build = build_lunarlab() if not args.skip_lunarlab else None
    baseline_build = build_lunarlab(args.baseline) if args.baseline else None
    gym_results = None if args.skip_gymnasium else bench_gymnasium(args.seconds, versions)
    baseline = None
    if baseline_build is not None:
        lunar_results, baseline = against_baseline(args.seconds, build, baseline_build)
    else:
        lunar_results = None if args.skip_lunarlab else bench_lunarlab(args.seconds, build)
    ratio = ratios(gym_results, lunar_results) if gym_results and lunar_results else None

    print_table(machine, gym_results, lunar_results, ratio)
    if baseline is not None:
        baseline["rev"] = args.baseline
        baseline["commit"] = subprocess.run(["git", "rev-parse", f"{args.baseline}^{{commit}}"], cwd=REPO_ROOT,
                                            capture_output=True, text=True, check=True).stdout.strip()
        print(f"this checkout / {args.baseline} (medians of {BASELINE_ROUNDS} alternating runs): "
              + ", ".join(f"{k} {v:.3f}x" for k, v in baseline["ratios"].items()))
    args.json_out.parent.mkdir(parents=True, exist_ok=True)
    report = {
        "machine": machine,
        "seconds": args.seconds,
        "gymnasium": gym_results,
        "lunarlab": lunar_results,
        "ratios": ratio,
        "baseline": baseline,
    }
    args.json_out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {args.json_out}")


if __name__ == "__main__":
    main()
