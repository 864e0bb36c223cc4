#!/usr/bin/env python3
"""Box2D built several ways, timed side by side in one run: one env's steps
per second (the throughput example's single-env figure) for each build, runs
alternating so that drift in the machine's speed falls on all of them.

    python3 bench/box2d_builds.py                 # 7 rounds of 2-second windows
    python3 bench/box2d_builds.py --rounds 3 --seconds 1
    python3 bench/box2d_builds.py --build-only    # build now, time later when idle
    python3 bench/box2d_builds.py --perf          # and where today's build spends its time

The builds (each in its own target folder under target/bench-box2d/):

- ``today``: this checkout as it builds (Box2D Release, -O3, in every profile);
- ``o2``: Box2D RelWithDebInfo (-O2 -g), what the release profile built before;
- ``lto``: Box2D's objects with gcc's link-time optimisation (-flto), linked by
  gcc's own linker (rustc's default lld cannot run gcc's LTO plugin);
- ``pgo``: gcc's profile-guided optimisation, as ``tools/build-pgo.sh`` builds
  it: Box2D built instrumented, the throughput example run on it for 3
  seconds (random-action episodes with resets, the vector env on one thread)
  to record the profile, then built again with -fprofile-use; the script
  then runs the recorded gymnasium episodes on it (``cargo test -p
  lunarlab-env``), bit for bit.

None changes the floating point (no FMA at baseline x86-64, no fast-math). Prints each build's median and its ratio to ``today``,
and writes bench/results/box2d_builds.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO_ROOT / "bench"))
from _machine import cpu  # noqa: E402

OUT_ROOT = REPO_ROOT / "target" / "bench-box2d"
EXAMPLE = ["-p", "lunarlab-env", "--features", "profile", "--example", "throughput"]
BUILDS: dict[str, dict[str, str]] = {
    "today": {},
    "o2": {"config": "profile.release.package.wrapped2d.debug=1"},
    "lto": {"CXXFLAGS": "-flto=auto -ffat-lto-objects",
            "RUSTFLAGS": "-Clink-arg=-flto=auto -Clink-arg=-O3 -Clinker-features=-lld"},
    "pgo": {"script": "tools/build-pgo.sh"},
}


def build(name: str, spec: dict[str, str]) -> Path:
    """Builds the throughput example as ``spec`` says; returns the binary."""
    target = OUT_ROOT / name
    env = dict(os.environ, CARGO_TARGET_DIR=str(target))
    if "script" in spec:  # it builds into $CARGO_TARGET_DIR/pgo
        env["CARGO_TARGET_DIR"] = str(OUT_ROOT)
        command = ["bash", spec["script"]]
    else:
        env.update({k: v for k, v in spec.items() if k != "config"})
        command = ["cargo", "build", "--release", "-q", *EXAMPLE]
        if "config" in spec:
            command += ["--config", spec["config"]]
    print(f"box2d builds: building {name}", file=sys.stderr)
    result = subprocess.run(command, cwd=REPO_ROOT, env=env, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"error: building {name} failed:\n{result.stderr[-3000:]}")
    return target / "release" / "examples" / "throughput"


def perf_shares(binary: Path, seconds: float) -> dict[str, float]:
    """Where one env's time goes in ``binary``: each symbol's share of the
    samples of ``perf record`` (the symbols above 1%)."""
    data = OUT_ROOT / "perf.data"
    subprocess.run(["perf", "record", "-q", "-o", str(data), str(binary), "--seconds", f"{seconds:g}",
                    "--threads", "1"], check=True, capture_output=True)
    out = subprocess.run(["perf", "report", "-i", str(data), "--stdio", "--no-children", "--sort", "symbol"],
                         check=True, capture_output=True, text=True).stdout
    shares = {}
    for line in out.splitlines():
        parts = line.split(maxsplit=2)
        if len(parts) == 3 and parts[0].endswith("%") and parts[1] == "[.]":
            share = round(float(parts[0].rstrip("%")) / 100, 4)
            symbol = parts[2].split("  ")[0].strip()  # perf pads the column with spaces and dashes
            if share >= 0.01:
                shares[symbol] = share
    return shares


def single_steps(binary: Path, seconds: float) -> float:
    out = subprocess.run([str(binary), "--seconds", f"{seconds:g}", "--threads", "1"],
                         check=True, capture_output=True, text=True).stdout
    return float(json.loads(out.strip().splitlines()[-1])["single_steps_per_s"])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--build-only", action="store_true",
                        help="build (and record the PGO profile), then stop: time later, on an idle machine")
    parser.add_argument("--perf", action="store_true",
                        help="also record where today's build spends one env's time (needs perf)")
    parser.add_argument("--json-out", type=Path, default=REPO_ROOT / "bench" / "results" / "box2d_builds.json")
    args = parser.parse_args()
    binaries = {name: build(name, spec) for name, spec in BUILDS.items()}
    if args.build_only:
        return 0
    cpu_name, _ = cpu()
    machine = {"cpu": cpu_name, "cores": os.cpu_count(), "load_average_at_start": [round(x, 2) for x in os.getloadavg()]}
    runs: dict[str, list[float]] = {name: [] for name in BUILDS}
    for _ in range(args.rounds):
        for name, binary in binaries.items():
            runs[name].append(single_steps(binary, args.seconds))
    medians = {name: statistics.median(v) for name, v in runs.items()}
    ratios = {name: medians[name] / medians["today"] for name in BUILDS}
    print(f"machine: {machine['cpu']}, {machine['cores']} cores "
          f"(load average at start {machine['load_average_at_start'][0]})")
    print(f"{'build':<6} | {'steps/s (median)':>16} | {'min':>8} | {'max':>8} | vs today")
    for name in BUILDS:
        print(f"{name:<6} | {medians[name]:>16,.0f} | {min(runs[name]):>8,.0f} | "
              f"{max(runs[name]):>8,.0f} | {ratios[name]:.3f}x")
    shares = perf_shares(binaries["today"], args.seconds) if args.perf else None
    if shares:
        print("today's build, share of one env's time: "
              + ", ".join(f"{k} {v:.1%}" for k, v in list(shares.items())[:6]))
    report = {"machine": machine, "rounds": args.rounds, "seconds": args.seconds, "perf_today": shares,
              "builds": {name: {k: v for k, v in spec.items()} for name, spec in BUILDS.items()},
              "runs": runs, "medians": medians, "ratios": ratios}
    args.json_out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.json_out.with_name(args.json_out.name + ".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n")
    tmp.replace(args.json_out)
    print(f"wrote {args.json_out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
