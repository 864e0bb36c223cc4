"""Demonstrations from any teacher: lunarlab's episode file written by
record_demos (or converted from a Minari dataset) trains dqn-guided; the
controller's own episodes give the run the compiled controller gives; bad
files raise InvalidDemos with nothing written."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import lunarlab

SMALL = {"episodes": 4, "guide.demo_episodes": 2}


def controller(obs: np.ndarray) -> int:
    return int(lunarlab.heuristic_action(obs))


def train(out: Path, demos: Path | None = None) -> lunarlab.Run:
    return lunarlab.train(
        "dqn-guided", seeds=0, out=out, config=SMALL, eval_episodes=2, progress=False, demos=demos
    )


def seed_files(run: Path) -> dict[str, bytes]:
    names = ("episodes.jsonl", "episodes.csv", "model.safetensors")
    return {name: (run / "seed-0" / name).read_bytes() for name in names}


def test_recorded_controller_episodes_train_what_the_controller_trains(tmp_path: Path) -> None:
    file = lunarlab.record_demos(
        controller, seeds=lunarlab.training_seeds(0, 2), out=tmp_path / "demos.jsonl", batched=False
    )
    train(tmp_path / "compiled")
    train(tmp_path / "file", file)
    assert seed_files(tmp_path / "compiled") == seed_files(tmp_path / "file")
    record = (tmp_path / "file" / "demos.toml").read_text()
    assert "replayed = 2" in record and "as_recorded = 0" in record


def test_bad_files_raise_invalid_demos_with_nothing_written(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with pytest.raises(lunarlab.InvalidDemos, match="missing.jsonl"):
        train(out, tmp_path / "missing.jsonl")
    file = lunarlab.record_demos(controller, seeds=[5, 6], out=tmp_path / "d.jsonl", batched=False)
    lines = file.read_text().splitlines()
    episode = json.loads(lines[2])
    episode["observations"][4][0] += 1e-3
    file.write_text("\n".join([lines[0], lines[1], json.dumps(episode)]) + "\n")
    with pytest.raises(lunarlab.InvalidDemos, match=r"episode 1 \(seed 6\).*after step 4"):
        train(out, file)
    windy = lunarlab.record_demos(
        controller, seeds=[5, 6], out=tmp_path / "w.jsonl", batched=False, env_kwargs={"gravity": -9.0}
    )
    with pytest.raises(lunarlab.InvalidDemos, match="another environment"):
        train(out, windy)
    assert not out.exists()


def minari_dataset(root: Path, dataset_id: str, episodes: list[dict[str, Any]], env_id: str = "LunarLander-v3") -> Path:
    """A local Minari dataset of `episodes` (of gymnasium's env `env_id`),
    written by minari itself into `root`; returns its folder."""
    minari = pytest.importorskip("minari")
    import gymnasium
    from minari.data_collector import EpisodeBuffer

    env = gymnasium.make(env_id)
    buffers = [
        EpisodeBuffer(
            id=i, seed=e["seed"], observations=np.asarray(e["observations"]),
            actions=np.asarray(e["actions"]), rewards=e["rewards"],
            terminations=[e["terminated"] and j == len(e["actions"]) - 1 for j in range(len(e["actions"]))],
            truncations=[e["truncated"] and j == len(e["actions"]) - 1 for j in range(len(e["actions"]))],
        )
        for i, e in enumerate(episodes)
    ]
    minari.create_dataset_from_buffers(dataset_id, buffers, env=env, eval_env=env, algorithm_name="random")
    return root / dataset_id


@pytest.fixture
def minari_root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Minari's local datasets and lunarlab's converted datasets, in tmp_path."""
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    return tmp_path / "minari"


def gymnasium_episodes(seeds: list[int | None]) -> list[dict[str, Any]]:
    """Gymnasium's own LunarLander flown by random actions."""
    import gymnasium

    env = gymnasium.make("LunarLander-v3")
    rng = np.random.default_rng(1)
    out = []
    for i, seed in enumerate(seeds):
        obs, _ = env.reset(seed=seed if seed is not None else 100 + i)
        e: dict[str, Any] = {"seed": seed, "actions": [], "observations": [obs], "rewards": []}
        done = False
        while not done:
            a = int(rng.integers(0, 4))
            obs, r, term, trunc, _ = env.step(a)
            e["actions"].append(a)
            e["observations"].append(obs)
            e["rewards"].append(float(r))
            done = term or trunc
        e["terminated"], e["truncated"] = bool(term), bool(trunc)
        out.append(e)
    return out


def test_a_minari_dataset_of_gymnasium_episodes_trains_and_counts_its_steps(tmp_path: Path, minari_root: Path) -> None:
    episodes = gymnasium_episodes([7, 8, None])
    dataset = minari_dataset(minari_root, "gymnasium/random-v0", episodes)
    out = tmp_path / "run"
    lunarlab.train(
        "dqn-guided", seeds=0, out=out, config={"episodes": 4, "guide.demo_episodes": 3},
        eval_episodes=2, progress=False, demos=dataset,
    )
    rows = [json.loads(line) for line in (out / "seed-0" / "episodes.jsonl").read_text().splitlines()]
    # Seeded episodes are lunarlab's replay (which may drift from gymnasium's
    # after the first leg contact); the unseeded one is as recorded.
    assert [r["env_steps"] for r in rows] == np.cumsum([r["length"] for r in rows]).tolist()
    assert rows[2]["length"] == len(episodes[2]["actions"])
    record = (out / "demos.toml").read_text()
    assert "replayed = 2" in record and "as_recorded = 1" in record


def test_a_minari_dataset_of_another_env_is_refused(tmp_path: Path, minari_root: Path) -> None:
    import gymnasium

    env = gymnasium.make("CartPole-v1")
    obs, _ = env.reset(seed=1)
    episode = {"seed": 1, "actions": [0], "observations": [obs, env.step(0)[0]], "rewards": [1.0],
               "terminated": False, "truncated": True}
    dataset = minari_dataset(minari_root, "gymnasium/cartpole-v0", [episode], env_id="CartPole-v1")
    with pytest.raises(lunarlab.InvalidDemos, match="CartPole-v1"):
        lunarlab.convert_minari(dataset, tmp_path / "x.jsonl")
    with pytest.raises(lunarlab.InvalidDemos, match="CartPole-v1"):
        train(tmp_path / "run", dataset)
    assert not (tmp_path / "x.jsonl").exists() and not (tmp_path / "run").exists()


def test_record_demos_writes_a_minari_dataset_that_trains_what_the_controller_trains(
    tmp_path: Path, minari_root: Path
) -> None:
    minari = pytest.importorskip("minari")
    seeds = lunarlab.training_seeds(0, 2)
    lunarlab.record_demos(
        controller, seeds=seeds, out=tmp_path / "demos.jsonl", batched=False, minari_id="lunarlab/controller-v0"
    )
    dataset = minari.load_dataset("lunarlab/controller-v0")
    assert dataset.total_episodes == 2 and dataset.spec.env_spec.id == "lunarlab/LunarLander-v3"
    assert [e.id for e in dataset.iterate_episodes()] == [0, 1]
    train(tmp_path / "compiled")
    train(tmp_path / "from-minari", minari_root / "lunarlab" / "controller-v0")
    assert seed_files(tmp_path / "compiled") == seed_files(tmp_path / "from-minari")
    with pytest.raises(lunarlab.InvalidDemos, match="exists"):
        lunarlab.record_demos(
            controller, seeds=seeds, out=tmp_path / "again.jsonl", batched=False, minari_id="lunarlab/controller-v0"
        )
    assert not (tmp_path / "again.jsonl").exists()


def test_a_missing_minari_raises_missing_dependency_with_nothing_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "minari", None)  # import minari raises ImportError
    with pytest.raises(lunarlab.MissingDependency, match=r"pip install 'minari\[hdf5\]'"):
        lunarlab.record_demos(controller, seeds=[1], out=tmp_path / "d.jsonl", batched=False, minari_id="x/y-v0")
    assert not (tmp_path / "d.jsonl").exists()


def test_a_policy_acting_outside_the_action_space_raises_invalid_action(tmp_path: Path) -> None:
    with pytest.raises(lunarlab.InvalidAction):
        lunarlab.record_demos(lambda obs: 7, seeds=[1], out=tmp_path / "d.jsonl", batched=False)
    assert not (tmp_path / "d.jsonl").exists()
