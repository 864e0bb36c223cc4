"""Shared fixtures: the recorded gymnasium episodes and the `lunarlab` binary."""

from __future__ import annotations

import gzip
import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
RECORDED = REPO / "fixtures" / "gymnasium" / "episodes.jsonl.gz"


def recorded_episodes() -> list[dict[str, Any]]:
    """Every episode tools/record_gymnasium.py recorded from gymnasium 1.4.0."""
    with gzip.open(RECORDED, "rt") as f:
        return [json.loads(line) for line in f]


def env_kwargs(episode: dict[str, Any]) -> dict[str, Any]:
    """The `gymnasium.make` kwargs an episode was recorded with."""
    keys = ("continuous", "gravity", "enable_wind", "wind_power", "turbulence_power")
    return {key: episode[key] for key in keys}


@pytest.fixture(scope="session")
def lunarlab_bin() -> Path:
    """The `lunarlab` command line: $LUNARLAB_BIN, or the debug build
    `cargo test --workspace` leaves behind ($CARGO_TARGET_DIR/debug where
    that is set), built if it is missing."""
    if "LUNARLAB_BIN" in os.environ:
        return Path(os.environ["LUNARLAB_BIN"])
    binary = REPO / os.environ.get("CARGO_TARGET_DIR", "target") / "debug" / "lunarlab"
    if not binary.exists():
        cargo = shutil.which("cargo")
        if cargo is None:
            pytest.skip("no lunarlab binary and no cargo to build one (set LUNARLAB_BIN)")
        subprocess.run([cargo, "build", "-q", "-p", "lunarlab-cli"], cwd=REPO, check=True)
    return binary


def folder_bytes(root: Path) -> dict[str, bytes]:
    """Every file of a run folder by relative path, run.toml without its
    recorded command (the one thing that differs by design)."""
    files = {}
    for path in sorted(root.rglob("*")):
        if path.is_file():
            data = path.read_bytes()
            if path.name == "run.toml":
                data = data[: data.index(b"command = [")]
            files[str(path.relative_to(root))] = data
    return files


def assert_same_folders(a: Path, b: Path) -> None:
    left, right = folder_bytes(a), folder_bytes(b)
    assert sorted(left) == sorted(right)
    for name in left:
        assert left[name] == right[name], f"{name} differs between {a} and {b}"
