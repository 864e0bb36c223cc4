"""TensorBoard scalars read back with TensorBoard's own reader
(`EventAccumulator`): every value the run's tables also hold (returns,
lengths, epsilons, TD loss, mean Q, validation scores and success rates)
at its env step, equal to the table's value rounded to float32, the
precision TensorBoard stores; and a run stopped by SIGINT or SIGKILL and
resumed has every step exactly once, the same scalars as one never
stopped."""

from __future__ import annotations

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

pytest.importorskip("tensorboard")
from tensorboard.backend.event_processing.event_accumulator import (  # noqa: E402
    EventAccumulator,
)

EVAL_EPISODES = 2
# DQN under lunarlab's protocol, cut to a few seconds, validating every 3
# episodes so that every kind of scalar is written.
CONFIG: dict[str, Any] = {"stop": {"env_steps": 1500}, "validation": {"every": 3, "episodes": 2}}
EPISODE_TAGS = {
    "episode/return": "score",
    "episode/length": "length",
    "episode/epsilon": "epsilon",
    "train/loss": "loss",
    "train/mean_q": "mean_q",
}
CHECK_TAGS = {"validation/score": "score", "validation/success": "success"}


def scalars(folder: Path) -> dict[str, list[tuple[int, float]]]:
    """Every scalar of the one event file in `folder`, (step, value) per
    tag in file order, every event kept: no sampling (size 0) and no
    purging of steps that go backwards, which would hide a step written
    twice."""
    files = [p.name for p in folder.iterdir()]
    assert len(files) == 1 and files[0].startswith("events.out.tfevents."), files
    acc = EventAccumulator(str(folder), size_guidance={"scalars": 0}, purge_orphaned_data=False)
    acc.Reload()
    return {
        tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]
    }


def column(rows: Any, name: str) -> np.ndarray:
    """A table's column as float64 (missing values as NaN)."""
    return np.asarray([np.nan if v is None else v for v in list(rows[name])], dtype=np.float64)


def as_float32(values: np.ndarray) -> list[float]:
    return [float(v) for v in values.astype(np.float32)]


def test_scalars_hold_the_tables_values_at_float32(tmp_path: Path) -> None:
    tb = tmp_path / "tb"
    run = lunarlab.train("dqn", seeds=[0, 1], out=tmp_path / "run", protocol="lunarlab",
                         config=CONFIG, eval_episodes=EVAL_EPISODES, progress=False,
                         tensorboard=tb)
    assert sorted(p.name for p in tb.iterdir()) == ["seed-0", "seed-1"]
    assert not list((tmp_path / "run").rglob("events.out.tfevents.*")), "kept outside the run"
    for seed in run.seeds:
        found = scalars(tb / f"seed-{seed}")
        episodes, checks = run.episodes(seed), run.validation(seed)
        steps = [int(s) for s in list(episodes["env_steps"])]
        for tag, name in EPISODE_TAGS.items():
            values = column(episodes, name)
            present = ~np.isnan(values)
            want = list(zip(np.asarray(steps)[present].tolist(), as_float32(values[present])))
            assert found[tag] == want, f"seed {seed}: {tag}"
        assert len(found["train/loss"]) > 0, "updates ran"
        for tag, name in CHECK_TAGS.items():
            check_steps = [int(s) for s in list(checks["env_steps"])]
            want = list(zip(check_steps, as_float32(column(checks, name))))
            assert found[tag] == want and want, f"seed {seed}: {tag}"
        rates = found["time/steps_per_second"]
        assert [s for s, _ in rates] == steps and all(r > 0 for _, r in rates)


def test_a_bad_tensorboard_value_is_refused_naming_it(tmp_path: Path) -> None:
    with pytest.raises(lunarlab.InvalidConfig, match=r"log\.tensorboard = 3"):
        lunarlab.train("dqn", out=tmp_path / "run", config={"log": {"tensorboard": 3}},
                       progress=False)
    assert not (tmp_path / "run").exists()


def without_time(found: dict[str, list[tuple[int, float]]]) -> dict[str, list[tuple[int, float]]]:
    return {tag: points for tag, points in found.items() if not tag.startswith("time/")}


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGKILL], ids=["sigint", "sigkill"])
def test_a_resumed_run_has_every_step_once(tmp_path: Path, stop: signal.Signals) -> None:
    config = {**CONFIG, "stop": {"env_steps": 3000}}
    # Python leaves SIGINT ignored if it started so (a background job of a
    # script): the child asks for the KeyboardInterrupt whatever it inherits.
    script = textwrap.dedent(f"""
        import signal
        signal.signal(signal.SIGINT, signal.default_int_handler)
        import lunarlab
        lunarlab.train("dqn", seeds=[0], out={str(tmp_path / 'stopped')!r}, protocol="lunarlab",
                       config={config!r}, eval_episodes={EVAL_EPISODES}, progress=False,
                       tensorboard={str(tmp_path / 'tb-stopped')!r})
    """)
    # The seed pauses after its episode 4 until the signal (a testing hook of
    # lunarlab-train): training cannot end before it lands, on any machine.
    env = {**os.environ, "LUNARLAB_PAUSE_AFTER_EPISODES": "4"}
    child = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True,
                             env=env)
    log = tmp_path / "stopped" / "seed-0" / "episodes.jsonl"
    deadline = time.monotonic() + 300
    while not (log.is_file() and log.read_text().count("\n") == 4):
        assert child.poll() is None, child.stderr.read() if child.stderr else ""
        assert time.monotonic() < deadline, "training did not pause"
        time.sleep(0.02)
    child.send_signal(stop)
    _, stderr = child.communicate(timeout=120)
    assert child.returncode == -stop, stderr
    events = tmp_path / "tb-stopped" / "seed-0"
    if stop == signal.SIGKILL:
        # A crash mid-write leaves a torn record after the last checkpoint.
        (file,) = events.iterdir()
        with open(file, "ab") as f:
            f.write(file.read_bytes()[-30:])

    resumed = lunarlab.open_run(tmp_path / "stopped").resume(
        eval_episodes=EVAL_EPISODES, progress=False)
    assert resumed.finished
    lunarlab.train("dqn", seeds=[0], out=tmp_path / "straight", protocol="lunarlab",
                   config=config, eval_episodes=EVAL_EPISODES, progress=False,
                   tensorboard=tmp_path / "tb-straight")
    found = without_time(scalars(events))
    assert found == without_time(scalars(tmp_path / "tb-straight" / "seed-0"))
    for tag, points in found.items():
        steps = [step for step, _ in points]
        assert steps == sorted(set(steps)), f"{tag}: a step twice or out of order"
    assert len(found["episode/return"]) == len(resumed.episodes(0)) > 4
