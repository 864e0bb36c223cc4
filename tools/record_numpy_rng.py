#!/usr/bin/env python3
"""Record numpy random streams for lunarlab-rng's bit-exactness tests.

Writes fixtures/numpy/rng_streams.json: for each seed, SeedSequence state
words, raw PCG64 outputs, a gymnasium LunarLander-style draw sequence and a
fixed script of integers()/uniform() calls that exercises every bounded
integer path and numpy's buffered 32-bit draws.

Usage:
    python3 tools/record_numpy_rng.py [--venv DIR] [--numpy SPEC] [--out FILE]
    python3 tools/record_numpy_rng.py --no-venv   # use this interpreter's numpy

By default it creates (once) a virtual environment at .venv-numpy in the repo
root (gitignored), installs numpy there with pip, and re-runs itself inside it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DEFAULT_VENV = REPO / ".venv-numpy"
DEFAULT_OUT = REPO / "fixtures" / "numpy" / "rng_streams.json"

# Seeds recorded in full: 0..199 plus ones that need two, three or four
# 32-bit entropy words.
SEEDS = list(range(200)) + [
    2**32 + 5,
    2**63 - 1,
    12345678901234567890,
    2**64 - 1,
    2**64,
    2**96 + 3,
    2**128 - 1,
]

# LunarLander's constants behind the gymnasium-style sequence.
TERRAIN_HIGH = 400 / 30 / 2  # H / 2 with VIEWPORT_H=400, SCALE=30
TERRAIN_POINTS = 12  # CHUNKS + 1
INITIAL_RANDOM = 1000.0
DISPERSION_PAIRS = 10

# The mixed script, one call per entry:
# ["integers", low, high, endpoint, size] or ["uniform", low, high, size]
# or ["random"]. size None means a scalar call.
MIXED_OPS = [
    ["integers", 0, 4, False, None],
    ["uniform", 0.0, 1.0, None],
    ["integers", 0, 4, False, None],
    ["integers", 0, 4, False, None],
    ["integers", 0, 2**40, False, None],
    ["integers", 0, 4, False, None],
    ["integers", -(2**62), 2**62, False, None],
    ["random"],
    ["integers", -9999, 9999, False, None],
    ["uniform", -1.0, 1.0, None],
    ["integers", 0, 2**31 + 1, False, None],  # 32-bit Lemire, ~50% rejection
    ["integers", 0, 2**31 + 1, False, None],
    ["integers", 0, 2**32, False, None],  # range 2^32: one raw 32-bit draw
    ["integers", 0, 2**32 + 1, False, None],  # smallest 64-bit Lemire range
    ["integers", 5, 6, False, None],  # single value: no draw at all
    ["integers", -(2**63), 2**62 + 1, False, None],  # 64-bit, ~25% rejection
    ["integers", -(2**63), 2**63 - 1, True, None],  # full range: raw 64 bits
    ["integers", -(2**63), 2**63 - 1, False, None],
    ["integers", 0, 3, False, 5],
    ["uniform", -3.0, 7.0, 3],
    ["integers", -9999, 9999, False, 3],
    ["integers", 1, 2**31, True, None],
    ["random"],
    ["integers", 0, 4, False, None],
]


def ensure_venv(args: argparse.Namespace) -> None:
    """Re-run this script inside the numpy venv, creating it if needed."""
    venv = Path(args.venv).resolve()
    python = venv / "bin" / "python"
    if Path(sys.prefix).resolve() == venv:
        return
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    check = subprocess.run([str(python), "-c", "import numpy"], capture_output=True)
    if check.returncode != 0:
        subprocess.run(
            [str(python), "-m", "pip", "install", "--quiet", args.numpy], check=True
        )
    os.execv(str(python), [str(python), str(Path(__file__).resolve()), *sys.argv[1:]])


def int_words(n: int) -> list[int]:
    """Little-endian 32-bit words of a non-negative int (0 is [0])."""
    words = [n & 0xFFFFFFFF]
    n >>= 32
    while n:
        words.append(n & 0xFFFFFFFF)
        n >>= 32
    return words


def f(x) -> str:
    """A double as its shortest round-tripping decimal text."""
    return repr(float(x))


def state_of(bitgen) -> list:
    """PCG64 state as [state, inc, has_uint32, uinteger]; 128-bit as text."""
    s = bitgen.state
    assert s["bit_generator"] == "PCG64"
    return [
        str(s["state"]["state"]),
        str(s["state"]["inc"]),
        int(s["has_uint32"]),
        int(s["uinteger"]),
    ]


def run_op(gen, op: list) -> list:
    """Perform one MIXED_OPS entry and return its outputs as a list."""
    if op[0] == "integers":
        _, low, high, endpoint, size = op
        out = gen.integers(low, high, size=size, dtype="int64", endpoint=endpoint)
        return [int(v) for v in (out if size is not None else [out])]
    if op[0] == "uniform":
        _, low, high, size = op
        out = gen.uniform(low, high, size=size)
        return [f(v) for v in (out if size is not None else [out])]
    assert op[0] == "random"
    return [f(gen.random())]


def record_seed(np, seed: int) -> dict:
    """Everything recorded for one integer seed."""
    ss = np.random.SeedSequence(seed)
    rec = {
        "seed": str(seed),
        "pool": [int(w) for w in ss.pool],
        "state_u64x4": [int(w) for w in ss.generate_state(4, np.uint64)],
        "state_u32x8": [int(w) for w in ss.generate_state(8, np.uint32)],
    }
    bitgen = np.random.PCG64(np.random.SeedSequence(seed))
    rec["pcg_state_seeded"] = state_of(bitgen)
    rec["raw"] = [int(v) for v in bitgen.random_raw(20)]

    gen = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
    reference = np.random.default_rng(seed)
    rec["gym_terrain"] = [f(v) for v in gen.uniform(0, TERRAIN_HIGH, size=TERRAIN_POINTS)]
    rec["gym_force"] = [f(gen.uniform(-INITIAL_RANDOM, INITIAL_RANDOM)) for _ in range(2)]
    rec["gym_wind"] = [int(gen.integers(-9999, 9999)) for _ in range(2)]
    rec["gym_dispersion"] = [
        f(gen.uniform(-1.0, 1.0)) for _ in range(2 * DISPERSION_PAIRS)
    ]
    rec["pcg_state_after_gym"] = state_of(gen.bit_generator)
    assert reference.uniform(0, TERRAIN_HIGH, size=TERRAIN_POINTS)[0] == float(
        rec["gym_terrain"][0]
    ), "default_rng(seed) must equal Generator(PCG64(SeedSequence(seed)))"

    gen = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
    rec["mixed"] = [run_op(gen, op) for op in MIXED_OPS]
    rec["pcg_state_after_mixed"] = state_of(gen.bit_generator)
    return rec


def seed_sequence_case(np, label: str, ss, words: list[int]) -> dict:
    """One SeedSequence built with explicit words, spawn key or pool size."""
    return {
        "label": label,
        "entropy_words": words,
        "spawn_key": [int(k) for k in ss.spawn_key],
        "pool_size": int(ss.pool_size),
        "pool": [int(w) for w in ss.pool],
        "state_u32x8": [int(w) for w in ss.generate_state(8, np.uint32)],
        "state_u64x4": [int(w) for w in ss.generate_state(4, np.uint64)],
        "raw": [int(v) for v in np.random.PCG64(ss).random_raw(5)],
    }


def seed_sequence_cases(np) -> list[dict]:
    """Spawn keys, spawned children, wide entropy, word arrays, big pools."""
    u32 = np.uint32
    wide = 2**200 + 12345
    cases = []
    for key in [(0,), (1,), (3, 5), (2**32 + 1,), (2**63, 7)]:
        cases.append(
            seed_sequence_case(np, f"0 key {key}", np.random.SeedSequence(0, spawn_key=key), [0])
        )
    cases.append(seed_sequence_case(np, "12345 key (9,)", np.random.SeedSequence(12345, spawn_key=(9,)), [12345]))
    cases.append(seed_sequence_case(np, "wide", np.random.SeedSequence(wide), int_words(wide)))
    cases.append(
        seed_sequence_case(np, "wide key (7,)", np.random.SeedSequence(wide, spawn_key=(7,)), int_words(wide))
    )
    for words in [[5, 0], [1, 2, 3, 4, 5, 6], [0, 0, 0, 0, 0], []]:
        arr = np.array(words, dtype=u32)
        cases.append(seed_sequence_case(np, f"words {words}", np.random.SeedSequence(arr), words))
        cases.append(
            seed_sequence_case(
                np, f"words {words} key (1,)", np.random.SeedSequence(arr, spawn_key=(1,)), words
            )
        )
    for pool_size in [5, 8]:
        for seed in [0, 12345, wide]:
            cases.append(
                seed_sequence_case(
                    np,
                    f"{seed} pool {pool_size}",
                    np.random.SeedSequence(seed, pool_size=pool_size),
                    int_words(seed),
                )
            )
    root = np.random.SeedSequence(42)
    children = root.spawn(3) + root.spawn(2)
    for i, child in enumerate(children):
        cases.append(seed_sequence_case(np, f"42 spawn child {i}", child, [42]))
    for i, grandchild in enumerate(children[1].spawn(2)):
        cases.append(seed_sequence_case(np, f"42 spawn child 1 grandchild {i}", grandchild, [42]))
    return cases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--venv", default=str(DEFAULT_VENV), help="venv directory to use/create")
    parser.add_argument("--numpy", default="numpy", help="pip requirement for numpy, e.g. numpy==2.4.6")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="fixture file to write")
    parser.add_argument("--no-venv", action="store_true", help="use the current interpreter's numpy")
    args = parser.parse_args()
    if not args.no_venv:
        ensure_venv(args)

    import numpy as np

    fixture = {
        "meta": {
            "numpy_version": np.__version__,
            "python_version": platform.python_version(),
            "machine": platform.machine(),
            "note": "u64/i64 as JSON integers, u128 and floats as decimal text (Python repr)",
        },
        "mixed_ops": MIXED_OPS,
        "seeds": [record_seed(np, seed) for seed in SEEDS],
        "seed_sequences": seed_sequence_cases(np),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # One record per line keeps the file compact yet diffable.
    with out.open("w") as fh:
        fh.write("{\n")
        fh.write(f'"meta": {json.dumps(fixture["meta"])},\n')
        fh.write(f'"mixed_ops": {json.dumps(fixture["mixed_ops"])},\n')
        for key in ["seeds", "seed_sequences"]:
            rows = ",\n".join(json.dumps(r, separators=(",", ":")) for r in fixture[key])
            end = ",\n" if key == "seeds" else "\n"
            fh.write(f'"{key}": [\n{rows}\n]{end}')
        fh.write("}\n")
    json.loads(out.read_text())
    print(f"wrote {out} ({out.stat().st_size} bytes) with numpy {np.__version__}")


if __name__ == "__main__":
    main()
