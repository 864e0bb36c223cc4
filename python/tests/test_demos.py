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


def minari_dataset(root: Path, episodes: list[dict[str, Any]], env_id: str = "LunarLander-v3") -> Path:
    """A Minari dataset folder of `episodes`, as Minari lays one out."""
    h5py = pytest.importorskip("h5py")
    (root / "data").mkdir(parents=True)
    with h5py.File(root / "data" / "main_data.hdf5", "w") as f:
        for i, e in enumerate(episodes):
            g = f.create_group(f"episode_{i}")
            if e["seed"] is not None:
                g.attrs["seed"] = e["seed"]
            g.create_dataset("observations", data=np.asarray(e["observations"], dtype=np.float32))
            g.create_dataset("actions", data=np.asarray(e["actions"], dtype=np.int64))
            g.create_dataset("rewards", data=np.asarray(e["rewards"]))
            n = len(e["actions"])
            g.create_dataset("terminations", data=np.arange(n) == n - 1 if e["terminated"] else np.zeros(n, bool))
            g.create_dataset("truncations", data=np.arange(n) == n - 1 if e["truncated"] else np.zeros(n, bool))
    spec = {"id": env_id, "kwargs": {}, "max_episode_steps": 1000}
    (root / "data" / "metadata.json").write_text(json.dumps({"env_spec": json.dumps(spec)}))
    return root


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


def test_a_minari_dataset_of_gymnasium_episodes_trains_and_counts_its_steps(tmp_path: Path) -> None:
    episodes = gymnasium_episodes([7, 8, None])
    dataset = minari_dataset(tmp_path / "random-v0", episodes)
    file = lunarlab.convert_minari(dataset, tmp_path / "random.jsonl")
    out = tmp_path / "run"
    lunarlab.train(
        "dqn-guided", seeds=0, out=out, config={"episodes": 4, "guide.demo_episodes": 3},
        eval_episodes=2, progress=False, demos=file,
    )
    rows = [json.loads(line) for line in (out / "seed-0" / "episodes.jsonl").read_text().splitlines()]
    # Seeded episodes are lunarlab's replay (which may drift from gymnasium's
    # after the first leg contact); the unseeded one is as recorded.
    assert [r["env_steps"] for r in rows] == np.cumsum([r["length"] for r in rows]).tolist()
    assert rows[2]["length"] == len(episodes[2]["actions"])
    record = (out / "demos.toml").read_text()
    assert "replayed = 2" in record and "as_recorded = 1" in record


def test_a_minari_dataset_of_another_env_is_refused(tmp_path: Path) -> None:
    dataset = minari_dataset(tmp_path / "cartpole", gymnasium_episodes([1]), env_id="CartPole-v1")
    with pytest.raises(lunarlab.InvalidDemos, match="CartPole-v1"):
        lunarlab.convert_minari(dataset, tmp_path / "x.jsonl")
    assert not (tmp_path / "x.jsonl").exists()
