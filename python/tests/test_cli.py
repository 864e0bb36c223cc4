"""The `lunarlab` command that `pip install .` puts on PATH is the command
line itself: the same run folders as the cargo-built binary, the same
errors and exit statuses, and `python -m lunarlab` too."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from conftest import assert_same_folders

SCRIPT = Path(sys.executable).parent / "lunarlab"
TRAIN = ["train", "--preset", "table1-q-learning", "--set", "episodes=20", "--seeds", "0,1",
         "--eval-episodes", "2"]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(SCRIPT), *args], capture_output=True, text=True)


def test_the_wheel_installs_the_command_line() -> None:
    assert SCRIPT.is_file()
    done = run("--version")
    assert done.returncode == 0 and done.stdout.startswith("lunarlab ")
    listed = run("presets")
    assert listed.returncode == 0 and "table1-q-learning" in listed.stdout
    module = subprocess.run([sys.executable, "-m", "lunarlab", "--version"],
                            capture_output=True, text=True)
    assert module.returncode == 0 and module.stdout == done.stdout


def test_it_trains_what_the_cargo_binary_trains(lunarlab_bin: Path, tmp_path: Path) -> None:
    by_wheel = run(*TRAIN, "--out", str(tmp_path / "wheel"))
    assert by_wheel.returncode == 0, by_wheel.stderr
    subprocess.run([str(lunarlab_bin), *TRAIN, "--out", str(tmp_path / "cargo")],
                   check=True, capture_output=True)
    assert_same_folders(tmp_path / "wheel", tmp_path / "cargo")
    evaluated = run("eval", str(tmp_path / "wheel"), "--episodes", "2")
    assert evaluated.returncode == 0 and "across seeds, average score" in evaluated.stdout


def test_errors_and_exit_statuses_are_the_command_lines(tmp_path: Path) -> None:
    bad_preset = run("train", "--preset", "no-such", "--out", str(tmp_path / "x"))
    assert bad_preset.returncode == 1
    assert bad_preset.stderr.startswith('error: unknown preset "no-such"')
    bad_flag = run("train", "--bogus")
    assert bad_flag.returncode == 2 and "unexpected argument '--bogus'" in bad_flag.stderr
    assert not (tmp_path / "x").exists()
