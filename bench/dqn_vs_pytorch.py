#!/usr/bin/env python3
"""Time one DQN update in PyTorch and in lunarlab-dqn, and print the ratios.

The update, identical on both sides: MLP 8 -> 256 -> 128 -> 64 -> 4 (ReLU),
target forward on s' (no grad), TD target r + gamma * max_a' Q_target(s', a')
* (1 - terminated), online forward on s, gather Q(s, a), MSE, backward, Adam
(lr 5e-4), soft update tau = 1e-3. "act" is one greedy forward at batch 1.
Single-threaded on both sides (torch.set_num_threads(1)); median over rounds
of thread CPU time, so the figures hold on a machine shared with other work.

    python3 bench/dqn_vs_pytorch.py            # creates .venv-torch on first use
    python3 bench/dqn_vs_pytorch.py --ms 3000 --no-ftz

Flush-to-zero: on by default on both sides (torch.set_flush_denormal(True),
lunarlab's FlushDenormals), off with --no-ftz.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv-torch"
REQUIREMENTS = Path(__file__).resolve().parent / "requirements-dqn-torch.txt"


def ensure_venv():
    """Re-runs this script inside .venv-torch, creating it if needed."""
    python = VENV / "bin" / "python"
    if Path(sys.prefix).resolve() == VENV.resolve():
        return
    if not python.exists():
        print(f"creating {VENV} and installing torch from PyPI (large download)", file=sys.stderr)
        subprocess.check_call([sys.executable, "-m", "venv", str(VENV)])
        subprocess.check_call([str(python), "-m", "pip", "install", "-q", "-r", str(REQUIREMENTS)])
    os.execv(str(python), [str(python), *sys.argv])


def time_us(fn, ms, inner):
    """Median µs per call over rounds of `inner` calls, in thread CPU time
    (robust to other processes sharing the cores, as the Rust side's)."""
    for _ in range(inner):
        fn()
    rounds = []
    start = time.perf_counter()
    while (time.perf_counter() - start) * 1e3 < ms or len(rounds) < 5:
        t = time.thread_time_ns()
        for _ in range(inner):
            fn()
        rounds.append((time.thread_time_ns() - t) / 1e3 / inner)
    return statistics.median(rounds)


def torch_bench(ms, ftz):
    import torch
    from torch import nn
    import torch.nn.functional as F

    torch.set_num_threads(1)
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


def rust_bench(ms, ftz):
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "lunarlab-dqn", "--example", "bench_update",
           "--", "--ms", str(ms)]
    if not ftz:
        cmd.append("--no-ftz")
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    results, extra = {}, {}
    for line in out.splitlines():
        row = json.loads(line)
        results[(row["what"], row["batch"])] = row["us"]
        extra[(row["what"], row["batch"])] = row
    return results, extra


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--ms", type=int, default=2000, help="milliseconds of timing per figure")
    parser.add_argument("--no-ftz", action="store_true", help="leave subnormal floats on, both sides")
    args = parser.parse_args()
    ensure_venv()
    ftz = not args.no_ftz
    rust, extra = rust_bench(args.ms, ftz)
    torch_results, version = torch_bench(args.ms, ftz)
    print(f"one thread each, flush-to-zero {'on' if ftz else 'off'}, PyTorch {version}")
    print(f"{'what':<18}{'lunarlab µs':>14}{'PyTorch µs':>14}{'speed-up':>10}{'GFLOP/s':>10}{'of peak':>9}")
    for key in [("update", 64), ("update", 1024), ("act", 1)]:
        r, t = rust[key], torch_results[key]
        row = extra[key]
        gflops = f"{row['gflops']:.1f}" if "gflops" in row else ""
        frac = f"{row['fraction_of_peak'] * 100:.0f}%" if "fraction_of_peak" in row else ""
        print(f"{key[0] + ' batch ' + str(key[1]):<18}{r:>14.1f}{t:>14.1f}{t / r:>9.2f}x{gflops:>10}{frac:>9}")
    peak = extra[("update", 64)]["peak_gflops"]
    print(f"peak: one core's AVX-512 FMA rate, 2 units x 16 lanes x 2 FLOP x clock = {peak:.0f} GFLOP/s;"
          " an update is 4 x batch x 43.3k x 2 FLOP")


if __name__ == "__main__":
    main()
