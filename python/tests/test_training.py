"""Training, evaluation and run folders from Python against the command line:
`lunarlab.train` writes the folder `lunarlab train` writes, byte for byte
(apart from the command each records), Ctrl-C from Python checkpoints and
resumes bit for bit, `lunarlab.evaluate` writes `lunarlab eval`'s eval.json,
and bad arguments raise `lunarlab.InvalidConfig` with nothing written."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import lunarlab
from conftest import assert_same_folders

EVAL_EPISODES = 3

# A tabular, a DQN and a continuous preset, each with budgets cut to a few
# seconds of the debug command line; the DQN and continuous ones validate
# (lunarlab's protocol) so that the validation table and best-validated
# weights are compared too.
CASES: dict[str, dict[str, Any]] = {
    "tabular": {
        "preset": "table1-q-learning",
        "protocol": "paper",
        "config": {"episodes": 40},
    },
    "dqn": {
        "preset": "dqn",
        "protocol": "lunarlab",
        "config": {"stop": {"env_steps": 1500}, "validation": {"every": 3, "episodes": 2}},
    },
    # The continuous family, guided by the controller, on small networks.
    "continuous": {
        "preset": "sac-guided",
        "protocol": "lunarlab",
        "config": {
            "hidden": [32, 32], "batch_size": 64,
            "guide": {"demo_episodes": 1, "pretrain_updates": 20},
            "stop": {"env_steps": 1500}, "validation": {"every_steps": 500, "episodes": 2},
        },
    },
}


def cli_sets(config: dict[str, Any]) -> list[str]:
    args = []
    for assignment in lunarlab.runs.settings(config):
        args += ["--set", assignment]
    return args


def cli_train(binary: Path, out: Path, case: dict[str, Any], seeds: str) -> None:
    subprocess.run(
        [str(binary), "train", "--preset", case["preset"], "--protocol", case["protocol"],
         *cli_sets(case["config"]), "--seeds", seeds, "--eval-episodes", str(EVAL_EPISODES),
         "--out", str(out)],
        check=True, capture_output=True,
    )


@pytest.mark.parametrize("name", sorted(CASES))
def test_train_writes_the_command_lines_run_folder(
    name: str, lunarlab_bin: Path, tmp_path: Path
) -> None:
    case = CASES[name]
    cli_train(lunarlab_bin, tmp_path / "cli", case, "0..2")
    run = lunarlab.train(
        case["preset"], seeds=range(2), out=tmp_path / "py", protocol=case["protocol"],
        config=case["config"], eval_episodes=EVAL_EPISODES, progress=False,
    )
    assert_same_folders(tmp_path / "cli", tmp_path / "py")
    assert run.finished and run.seeds == [0, 1] and run.preset == case["preset"]
    protocol = "" if case["protocol"] == "paper" else f"protocol={case['protocol']!r}, "
    assert run.manifest["command"] == [
        f"lunarlab.train(preset={case['preset']!r}, seeds=[0, 1], out={str(tmp_path / 'py')!r}, "
        f"{protocol}config={case['config']!r}, eval_episodes=3)"
    ]


def test_ctrl_c_checkpoints_and_resumes_bit_for_bit(tmp_path: Path) -> None:
    case = {"stop": {"env_steps": 6000}, "validation": {"every": 3, "episodes": 2}}
    # Python leaves SIGINT ignored if it started so (a background job of a
    # script): the child asks for the KeyboardInterrupt whatever it inherits.
    script = textwrap.dedent(f"""
        import signal
        signal.signal(signal.SIGINT, signal.default_int_handler)
        import lunarlab
        lunarlab.train("dqn", seeds=[0, 1], out={str(tmp_path / 'stopped')!r}, protocol="lunarlab",
                       config={case!r}, eval_episodes={EVAL_EPISODES}, progress=False)
    """)
    # Every seed pauses after its episode 3 until the signal (a testing hook
    # of lunarlab-train): training cannot end before it lands.
    env = {**os.environ, "LUNARLAB_PAUSE_AFTER_EPISODES": "3"}
    child = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True,
                             env=env)
    log = tmp_path / "stopped" / "seed-0" / "episodes.jsonl"
    deadline = time.monotonic() + 300
    while not (log.is_file() and log.read_text().count("\n") == 3):
        assert child.poll() is None, child.stderr.read() if child.stderr else ""
        assert time.monotonic() < deadline, "training did not pause"
        time.sleep(0.02)
    child.send_signal(signal.SIGINT)
    _, stderr = child.communicate(timeout=120)
    assert child.returncode == -signal.SIGINT, stderr  # an uncaught KeyboardInterrupt
    assert "KeyboardInterrupt: training interrupted: checkpoints are in" in stderr, stderr
    assert "lunarlab.open_run(" in stderr
    stopped = lunarlab.open_run(tmp_path / "stopped")
    assert not stopped.finished
    assert (tmp_path / "stopped" / "seed-0" / "checkpoint.bin").is_file()
    assert log.read_text().count("\n") == 3

    resumed = stopped.resume(eval_episodes=EVAL_EPISODES, progress=False)
    assert resumed.finished
    lunarlab.train("dqn", seeds=[0, 1], out=tmp_path / "straight", protocol="lunarlab",
                   config=case, eval_episodes=EVAL_EPISODES, progress=False)
    assert_same_folders(tmp_path / "stopped", tmp_path / "straight")


@pytest.fixture(scope="module")
def tabular_run(tmp_path_factory: pytest.TempPathFactory) -> lunarlab.Run:
    out = tmp_path_factory.mktemp("runs") / "q"
    return lunarlab.train("table1-q-learning", seeds="0..2", out=out, config={"episodes": 30},
                          eval_episodes=EVAL_EPISODES, progress=False)


def test_run_tables_as_dataframes_and_structured_arrays(
    tabular_run: lunarlab.Run, monkeypatch: pytest.MonkeyPatch
) -> None:
    pd = pytest.importorskip("pandas")
    episodes = tabular_run.episodes()
    assert isinstance(episodes, pd.DataFrame)
    assert list(episodes.columns[:3]) == ["run_seed", "episode", "seed"]
    assert len(episodes) == 60 and sorted(set(episodes["run_seed"])) == [0, 1]
    recorded = [json.loads(line) for line in
                (tabular_run.path / "seed-1" / "episodes.jsonl").read_text().splitlines()]
    assert list(tabular_run.episodes(1)["score"]) == [row["score"] for row in recorded]

    metrics = tabular_run.metrics()
    result = json.loads((tabular_run.path / "seed-0" / "result.json").read_text())
    assert metrics["average_score"][0] == result["evaluation"]["metrics"]["average_score"]["mean"]

    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError
    array = tabular_run.episodes(1)
    assert isinstance(array, np.ndarray) and array.dtype.names is not None
    assert array["episode"].dtype == np.int64 and array["score"].dtype == np.float64
    assert list(array["score"]) == [row["score"] for row in recorded]
    assert np.isnan(array["loss"]).all()  # tabular agents record no loss


def test_evaluate_writes_what_lunarlab_eval_writes(
    tabular_run: lunarlab.Run, lunarlab_bin: Path
) -> None:
    subprocess.run([str(lunarlab_bin), "eval", str(tabular_run.path), "--episodes", "4",
                    "--seed-offset", "7"], check=True, capture_output=True)
    by_cli = (tabular_run.path / "eval.json").read_bytes()
    evaluation = lunarlab.evaluate(tabular_run, episodes=4, seed_offset=7)
    assert (tabular_run.path / "eval.json").read_bytes() == by_cli
    report = json.loads(by_cli)
    assert evaluation.metrics["average_score"].mean == report["average_score"]["mean"]
    assert evaluation.metrics["average_score"].low == report["average_score"]["mean_ci"][0]
    assert evaluation.first_seed == 2**40 + 7 and evaluation.episodes_per_seed == 4
    assert set(evaluation.metrics) == set(lunarlab.runs.METRICS)
    assert "average_score" in str(evaluation)


def test_policy_and_training_evaluation(tabular_run: lunarlab.Run) -> None:
    policy = tabular_run.policy(1)
    assert policy.seed == 1 and policy.algorithm == "q-learning"
    summary = tabular_run.evaluation()
    assert summary.metrics["probability_of_success"].n == 2
    assert list(summary.per_seed["seed"]) == [0, 1]


def test_open_run_of_a_folder_the_command_line_made(lunarlab_bin: Path, tmp_path: Path) -> None:
    cli_train(lunarlab_bin, tmp_path / "cli", CASES["tabular"], "3")
    run = lunarlab.open_run(tmp_path / "cli")
    assert run.seeds == [3] and run.finished and run.algorithm == "q-learning"
    assert run.manifest["command"][1:3] == ["train", "--preset"]
    assert run.validation().empty  # the paper's protocol does not validate
    with pytest.raises(FileNotFoundError, match="no run at"):
        lunarlab.open_run(tmp_path / "nowhere")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"preset": "no-such-preset"}, 'unknown preset "no-such-preset"'),
        ({"config": {"nonsense_key": 1}}, "nonsense_key"),
        ({"config": {"episodes": -3}}, "episodes"),
        ({"config": {"episodes": object()}}, "config['episodes']"),
        ({"seeds": [-1]}, "run seed -1 is out of range"),
        ({"seeds": "x"}, '--seeds "x"'),
        ({"seeds": [1, 1]}, "run seed 1 is given twice"),
        ({"seeds": 2**32}, "run seed 4294967296 is out of range"),
        ({"protocol": "mine"}, "--protocol mine"),
        ({"jobs": 0}, "jobs = 0 is out of range"),
    ],
)
def test_bad_arguments_raise_invalid_config_and_write_nothing(
    kwargs: dict[str, Any], message: str, tmp_path: Path
) -> None:
    arguments = {"preset": "table1-q-learning", "out": tmp_path / "run", "progress": False, **kwargs}
    with pytest.raises(lunarlab.InvalidConfig, match=__import__("re").escape(message)):
        lunarlab.train(**arguments)
    assert not (tmp_path / "run").exists()


def test_an_existing_folder_is_refused_unless_forced(tabular_run: lunarlab.Run) -> None:
    with pytest.raises(FileExistsError, match="already exists"):
        lunarlab.train("table1-q-learning", out=tabular_run.path, progress=False)


def test_bad_evaluation_arguments(tabular_run: lunarlab.Run) -> None:
    with pytest.raises(lunarlab.InvalidConfig, match="episodes = 0 is out of range"):
        lunarlab.evaluate(tabular_run, episodes=0)
    with pytest.raises(lunarlab.InvalidConfig, match="epsilon = 2"):
        lunarlab.evaluate(tabular_run, epsilon=2.0)
    with pytest.raises(lunarlab.InvalidConfig, match="has no seed 9"):
        tabular_run.episodes(9)


def test_progress_lines_without_tqdm(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    lunarlab.train("table1-q-learning", seeds=[0], out=tmp_path / "q", config={"episodes": 5},
                   eval_episodes=1)
    err = capsys.readouterr().err
    assert "seed 0:" in err


def test_progress_bars_with_tqdm(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("tqdm")
    monkeypatch.setattr(lunarlab._progress, "_interactive", lambda: True)  # as on a terminal
    lunarlab.train("table1-q-learning", seeds=[0, 1], out=tmp_path / "q", config={"episodes": 5},
                   eval_episodes=1)
    err = capsys.readouterr().err
    assert "seed 0" in err and "seed 1" in err and "5/5" in err


def test_reproduce_tiny_from_python(tmp_path: Path) -> None:
    report = lunarlab.reproduce("tiny", out=tmp_path / "report", progress=False)
    assert report.index.is_file()
    assert report.index in report.written
    assert "total" in report.times
    with pytest.raises(lunarlab.InvalidConfig, match="no-such"):
        lunarlab.reproduce("no-such", out=tmp_path / "other", progress=False)
    assert not (tmp_path / "other").exists()


def test_example_trains_plots_and_prints(tmp_path: Path) -> None:
    example = Path(__file__).resolve().parents[2] / "examples" / "train_and_plot.py"
    done = subprocess.run(
        [sys.executable, str(example), "--out", str(tmp_path), "--seeds", "2", "--budget", "tiny"],
        capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert done.returncode == 0, done.stderr
    assert "average_score" in done.stdout
    if "matplotlib" in done.stdout:  # printed when matplotlib is missing
        return
    assert (tmp_path / "validation.png").is_file()
