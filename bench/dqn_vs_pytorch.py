#!/usr/bin/env python3
"""Time one DQN update in PyTorch and in lunarlab-dqn, and print the ratios.

The update, identical on both sides: MLP 8 -> 256 -> 128 -> 64 -> 4 (ReLU),
target forward on s' (no grad), TD target r + gamma * max_a' Q_target(s', a')
* (1 - terminated), online forward on s, gather Q(s, a), MSE, backward, Adam
(lr 5e-4), soft update tau = 1e-3. "act" is one greedy forward at batch 1.
On 1 and on 2 threads (torch.set_num_threads(n); lunarlab's DqnAgent::
set_threads(n), which gives the same bits on either), the same thread count
on both sides in each row. Each figure is the median wall-clock µs per call
over rounds; the whole comparison is repeated --repeats times, the two sides
interleaved, and the median of those is printed, so a noisy neighbour on a
shared machine hits both sides alike.

    python3 bench/dqn_vs_pytorch.py            # creates .venv-torch on first use
    python3 bench/dqn_vs_pytorch.py --ms 3000 --no-ftz --threads 1

Flush-to-zero: on by default on both sides (torch.set_flush_denormal(True),
lunarlab's FlushDenormals), off with --no-ftz.

lunarlab runs its fastest kernel path for this CPU (avx512, avx2 or
portable); `--kernels avx2,portable` times each named path in the same run
(every path gives the same bits, so only speed differs). The output names
the CPU and the path of every row, and "of peak" is against one core's FMA
rate measured on this CPU by a plain FMA loop.
"""

import os

import argparse
import json
import statistics
import subprocess
import time
from pathlib import Path

from _venvs import reexec_in

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv-torch"
REQUIREMENTS = Path(__file__).resolve().parent / "requirements-dqn-torch.txt"


def ensure_venv():
    """Re-runs this script inside its virtualenv, creating it if needed."""
    reexec_in(VENV, REQUIREMENTS, "torch")


def time_us(fn, ms, inner):
    """Median wall-clock µs per call over rounds of `inner` calls (wall
    time, as the Rust side's, since a second thread's work does not show in
    the caller's CPU time)."""
    for _ in range(inner):
        fn()
    rounds = []
    start = time.perf_counter()
    while (time.perf_counter() - start) * 1e3 < ms or len(rounds) < 5:
        t = time.perf_counter_ns()
        for _ in range(inner):
            fn()
        rounds.append((time.perf_counter_ns() - t) / 1e3 / inner)
    return statistics.median(rounds)


def torch_bench(ms, ftz, threads):
    import torch
    from torch import nn
    import torch.nn.functional as F

    torch.set_num_threads(threads)
    torch.set_flush_denormal(ftz)
    torch.manual_seed(0)

    def net():
        return nn.Sequential(
            nn.Linear(8, 256), nn.ReLU(), nn.Linear(256, 128), nn.ReLU(),
            nn.Linear(128, 64), nn.ReLU(), nn.Linear(64, 4))

    results = {}
    for batch in (64, 1024):
        online, target = net(), net()
        target.load_state_dict(online.state_dict())
        opt = torch.optim.Adam(online.parameters(), lr=5e-4)
        s = torch.rand(batch, 8) * 2 - 1
        s2 = s + (torch.rand(batch, 8) - 0.5) * 0.1
        a = torch.randint(0, 4, (batch, 1))
        r = torch.rand(batch, 1) * 4 - 2
        done = (torch.rand(batch, 1) < 0.01).float()
        gamma, tau = 0.99, 1e-3

        def update():
            with torch.no_grad():
                q_next = target(s2).max(1, keepdim=True)[0]
                y = r + gamma * q_next * (1 - done)
            q = online(s).gather(1, a)
            loss = F.mse_loss(q, y)
            opt.zero_grad()
            loss.backward()
            opt.step()
            with torch.no_grad():
                for tp, p in zip(target.parameters(), online.parameters()):
                    tp.mul_(1 - tau).add_(p, alpha=tau)

        for _ in range(300):
            update()
        results[("update", batch)] = time_us(update, ms, 100 if batch == 64 else 10)
        if batch == 64:
            obs = torch.tensor([[0.1, 1.2, 0.0, -0.3, 0.05, 0.0, 0.0, 0.0]])

            def act():
                with torch.no_grad():
                    return int(online(obs).argmax(1)[0])

            results[("act", 1)] = time_us(act, ms, 1000)
    return results, torch.__version__


def build_rust():
    subprocess.run(["cargo", "build", "--quiet", "--release", "-p", "lunarlab-dqn", "--example", "bench_update"],
                   cwd=ROOT, check=True)
    return ROOT / "target" / "release" / "examples" / "bench_update"


def rust_bench(binary, ms, ftz, threads, kernels):
    cmd = [str(binary), "--ms", str(ms), "--threads", str(threads)]
    if not ftz:
        cmd.append("--no-ftz")
    env = dict(os.environ)
    if kernels:
        env["LUNARLAB_KERNELS"] = kernels
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True, env=env).stdout
    results, extra = {}, {}
    for line in out.splitlines():
        row = json.loads(line)
        results[(row["what"], row["batch"])] = row["wall_us"]
        extra[(row["what"], row["batch"])] = row
    return results, extra


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--ms", type=int, default=2000, help="milliseconds of timing per figure")
    parser.add_argument("--no-ftz", action="store_true", help="leave subnormal floats on, both sides")
    parser.add_argument("--threads", default="1,2", help="thread counts to compare, e.g. 1 or 1,2")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repeats of the whole comparison")
    parser.add_argument("--kernels", default="",
                        help="lunarlab kernel paths to time, e.g. avx2,portable [default: the fastest]")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    ensure_venv()
    ftz = not args.no_ftz
    thread_counts = [int(t) for t in args.threads.split(",")]
    paths = args.kernels.split(",") if args.kernels else [""]
    binary = build_rust()
    runs = {(p, t): [] for p in paths for t in thread_counts}
    torch_runs = {t: [] for t in thread_counts}
    extra = {}
    version = None
    for _ in range(args.repeats):
        for threads in thread_counts:
            for path in paths:
                rust, extra[(path, threads)] = rust_bench(binary, args.ms, ftz, threads, path)
                runs[(path, threads)].append(rust)
            torch_results, version = torch_bench(args.ms, ftz, threads)
            torch_runs[threads].append(torch_results)
    keys = [("update", 64), ("update", 1024), ("act", 1)]
    first = extra[(paths[0], thread_counts[0])][("update", 64)]
    table = []
    print(f"{first['cpu']}; flush-to-zero {'on' if ftz else 'off'}, PyTorch {version}, median of {args.repeats}"
          " interleaved repeats, wall-clock µs per call")
    print(f"{'what':<18}{'threads':>8}{'path':>10}{'lunarlab µs':>14}{'PyTorch µs':>14}{'speed-up':>10}"
          f"{'lunarlab/PyTorch':>18}{'GFLOP/s':>10}{'of peak':>9}")
    for threads in thread_counts:
        for key in keys:
            if key[0] == "act" and threads != 1:
                continue
            t = statistics.median(run[key] for run in torch_runs[threads])
            for path in paths:
                r = statistics.median(run[key] for run in runs[(path, threads)])
                row = extra[(path, threads)][key]
                gflops = frac = ""
                measured = {}
                if key[0] == "update":
                    flop = 4 * key[1] * 43_264 * 2
                    gflops = f"{flop / r / 1e3:.1f}"
                    peak = row["peak_gflops"] * threads
                    frac = f"{flop / r / 1e3 / peak * 100:.0f}%"
                    measured = {"gflops": round(flop / r / 1e3, 1), "peak_gflops": round(row["peak_gflops"], 1),
                                "of_peak": round(flop / r / 1e3 / peak, 3)}
                print(f"{key[0] + ' batch ' + str(key[1]):<18}{threads:>8}{row['path']:>10}{r:>14.1f}{t:>14.1f}"
                      f"{t / r:>9.2f}x{r / t:>18.2f}{gflops:>10}{frac:>9}")
                table.append({"what": key[0], "batch": key[1], "threads": threads, "path": row["path"],
                              "lunarlab_us": round(r, 1), "pytorch_us": round(t, 1), "speedup": round(t / r, 2),
                              **measured})
    print(f"peak: one core's FMA rate measured by a plain FMA loop ({first['peak_simd']} vectors, 12 chains) ="
          f" {first['peak_gflops']:.0f} GFLOP/s per thread; an update is 4 x batch x 43.3k x 2 FLOP")
    if args.json:
        args.json.write_text(json.dumps({"cpu": first["cpu"], "pytorch": version, "ftz": ftz,
                                         "peak_gflops": first["peak_gflops"], "rows": table}, indent=2) + "\n")


if __name__ == "__main__":
    main()
