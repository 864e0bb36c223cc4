"""`lunarlab.load_policy` on runs trained here by `lunarlab train`: its greedy
actions replay the episodes `lunarlab` itself evaluated, step for step."""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import lunarlab

TEST_SEED_BASE = 2**40  # where `lunarlab train` starts its held-out episodes
EVAL_EPISODES = 3


def train(binary: Path, out: Path, algo: str, episodes: int, seeds: str, *extra: str) -> Path:
    subprocess.run(
        [str(binary), "train", "--algo", algo, "--set", f"episodes={episodes}",
         "--eval-episodes", str(EVAL_EPISODES), "--seeds", seeds, "--out", str(out), *extra],
        check=True, capture_output=True,
    )
    return out


@pytest.fixture(scope="module")
def runs(lunarlab_bin: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("runs")
    return {
        "dqn": train(lunarlab_bin, root / "dqn", "dqn", 8, "0,1"),
        "q-learning": train(lunarlab_bin, root / "q", "q-learning", 30, "0"),
        # The guided strong preset: dueling head, 3-step returns, prioritized
        # replay, the controller's demonstrations.
        "double-dqn-paper": train(
            lunarlab_bin, root / "guided", "double-dqn-paper", 6, "0",
            "--preset", "dqn-guided", "--set", "guide.demo_episodes=2",
        ),
        "layer-norm": train(
            lunarlab_bin, root / "ln", "dqn", 4, "0", "--set", "layer_norm=true",
        ),
        **{
            algo: train(
                lunarlab_bin, root / algo, algo, 6, "0", "--set", "hidden=[32, 32]",
                "--set", "batch_size=64", "--set", "learning_starts=300",
            )
            for algo in ("sac", "td3")
        },
    }


def replay_evaluation(policy: lunarlab.Policy, seed_dir: Path) -> None:
    recorded = json.loads((seed_dir / "result.json").read_text())["evaluation"]["episodes"]
    assert len(recorded) == EVAL_EPISODES
    env = gym.make("lunarlab/LunarLander-v3", **policy.env_kwargs)
    for k, episode in enumerate(recorded):
        obs, _ = env.reset(seed=TEST_SEED_BASE + k)
        score, length, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            score += reward
            length += 1
            done = terminated or truncated
        assert length == episode["length"]
        assert score == pytest.approx(episode["score"], rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("algo", ["dqn", "q-learning", "double-dqn-paper", "sac", "td3"])
def test_greedy_actions_replay_lunarlabs_own_evaluation(runs: dict[str, Path], algo: str) -> None:
    policy = lunarlab.load_policy(runs[algo] / "seed-0")
    assert (policy.algorithm, policy.seed, policy.heuristic) == (algo, 0, "off")
    replay_evaluation(policy, runs[algo] / "seed-0")


def test_batches_and_q_values(runs: dict[str, Path]) -> None:
    policy = lunarlab.load_policy(runs["dqn"], seed=1)
    assert policy.seed == 1
    batch = np.stack([gym.make("LunarLander-v3").reset(seed=s)[0] for s in range(6)])
    actions = policy(batch)
    q = policy.q_values(batch)
    assert actions.shape == (6,) and actions.dtype == np.int64
    assert q.shape == (6, 4) and q.dtype == np.float64
    assert np.array_equal(actions, np.argmax(q, axis=1))
    assert policy(batch[0]) == actions[0] and np.array_equal(policy.q_values(batch[0]), q[0])
    tabular = lunarlab.load_policy(runs["q-learning"])
    assert tabular.q_values(batch).shape == (6, 4)


def read_safetensors(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """A safetensors file with numpy alone: an 8-byte header length, a JSON
    header, then the raw little-endian tensors."""
    raw = path.read_bytes()
    n = int.from_bytes(raw[:8], "little")
    header = json.loads(raw[8:8 + n])
    meta = header.pop("__metadata__", {})
    data = raw[8 + n:]
    tensors = {}
    for name, t in header.items():
        assert t["dtype"] == "F32"
        begin, end = t["data_offsets"]
        tensors[name] = np.frombuffer(data[begin:end], dtype="<f4").reshape(t["shape"])
    return tensors, meta


def hidden_layers(t: dict[str, np.ndarray], batch: np.ndarray, layers: int) -> np.ndarray:
    """The hidden layers as docs/training.md writes them, with layer
    normalisation where the file has its tensors."""
    h = batch.astype(np.float64)
    for i in range(layers):
        z = h @ t[f"layers.{i}.weight"] + t[f"layers.{i}.bias"]
        if f"layers.{i}.ln.weight" in t:
            z = (z - z.mean(axis=1, keepdims=True)) / np.sqrt(z.var(axis=1, keepdims=True) + 1e-5)
            z = t[f"layers.{i}.ln.weight"] * z + t[f"layers.{i}.ln.bias"]
        h = np.maximum(z, 0.0)
    return h


def test_a_layer_normed_model_reads_with_a_plain_numpy_forward_pass(runs: dict[str, Path]) -> None:
    seed_dir = runs["layer-norm"] / "seed-0"
    t, _ = read_safetensors(seed_dir / "model.safetensors")
    assert [t[f"layers.{i}.ln.bias"].shape for i in range(3)] == [(256,), (128,), (64,)]
    assert "layers.3.ln.weight" not in t
    batch = np.stack([gym.make("LunarLander-v3").reset(seed=s)[0] for s in range(5)])
    q = hidden_layers(t, batch, 3) @ t["layers.3.weight"] + t["layers.3.bias"]
    policy = lunarlab.load_policy(seed_dir)
    np.testing.assert_allclose(policy.q_values(batch), q, rtol=1e-4, atol=1e-4)


def test_a_dueling_model_reads_with_a_plain_numpy_forward_pass(runs: dict[str, Path]) -> None:
    """The layout the README documents: the trunk's layers, then
    Q = V + A - mean(A) from the value and advantage tensors."""
    seed_dir = runs["double-dqn-paper"] / "seed-0"
    t, meta = read_safetensors(seed_dir / "model.safetensors")
    assert meta["head"] == "dueling"
    assert t["value.weight"].shape == (64, 1) and t["advantage.weight"].shape == (64, 4)
    batch = np.stack([gym.make("LunarLander-v3").reset(seed=s)[0] for s in range(5)])
    h = hidden_layers(t, batch, 3)
    v = h @ t["value.weight"] + t["value.bias"]
    a = h @ t["advantage.weight"] + t["advantage.bias"]
    q = v + a - a.mean(axis=1, keepdims=True)
    policy = lunarlab.load_policy(seed_dir)
    np.testing.assert_allclose(policy.q_values(batch), q, rtol=1e-4, atol=1e-4)


def test_bad_paths_and_seeds(runs: dict[str, Path], tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="no lunarlab run"):
        lunarlab.load_policy(tmp_path / "nothing")
    with pytest.raises(ValueError, match=r"has seeds \[0, 1\]: pass seed="):
        lunarlab.load_policy(runs["dqn"])
    with pytest.raises(ValueError, match="seed 7"):
        lunarlab.load_policy(runs["dqn"], seed=7)
    with pytest.raises(ValueError, match="seed=1 was asked for"):
        lunarlab.load_policy(runs["dqn"] / "seed-0", seed=1)
    with pytest.raises(ValueError, match=r"shape \(8,\) or \(N, 8\)"):
        lunarlab.load_policy(runs["q-learning"])(np.zeros((2, 3)))


def test_a_truncated_model_is_refused_with_both_checksums(runs: dict[str, Path], tmp_path: Path) -> None:
    """`load_policy` checks a finished seed's files against the sizes and
    sha256 its result.json recorded, as `lunarlab eval` does, with the same
    message."""
    run = shutil.copytree(runs["dqn"], tmp_path / "dqn")
    seed_dir = run / "seed-0"
    exports = json.loads((seed_dir / "result.json").read_text())["exports"]
    model = seed_dir / "model.safetensors"
    raw = model.read_bytes()
    assert exports["model.safetensors"] == {
        "bytes": len(raw), "sha256": hashlib.sha256(raw).hexdigest(),
    }
    lunarlab.load_policy(seed_dir)
    half = raw[: len(raw) // 2]
    model.write_bytes(half)
    expected = (
        f"{model} is damaged: its seed's result.json records {len(raw)} bytes with sha256 "
        f"{hashlib.sha256(raw).hexdigest()}, but the file has {len(half)} bytes with sha256 "
        f"{hashlib.sha256(half).hexdigest()}; restore it, or train the seed again"
    )
    with pytest.raises(ValueError, match=f"^{re.escape(expected)}$"):
        lunarlab.load_policy(seed_dir)
    model.write_bytes(raw)
    assert lunarlab.load_policy(seed_dir).seed == 0


def test_a_result_without_checksums_still_loads(runs: dict[str, Path], tmp_path: Path) -> None:
    run = shutil.copytree(runs["q-learning"], tmp_path / "q")
    result_path = run / "seed-0" / "result.json"
    result = json.loads(result_path.read_text())
    assert set(result.pop("exports")) == {"checkpoint.bin"}
    result_path.write_text(json.dumps(result))
    assert lunarlab.load_policy(run).algorithm == "q-learning"
    result_path.write_text('{"seed": 0, "episodes": ')
    with pytest.raises(ValueError, match="result.json is not a valid JSON file"):
        lunarlab.load_policy(run)


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_a_continuous_actor_reads_with_a_plain_numpy_forward_pass(
    runs: dict[str, Path], algo: str
) -> None:
    """The layout docs/training.md documents: ReLU layers, then tanh of the
    first two outputs (SAC's mean; TD3's action), in gymnasium's Box."""
    seed_dir = runs[algo] / "seed-0"
    t, meta = read_safetensors(seed_dir / "model.safetensors")
    assert meta["format"] == "lunarlab-ac-actor" and meta["algorithm"] == algo
    assert t["layers.2.weight"].shape == (32, 4 if algo == "sac" else 2)
    batch = np.stack([gym.make("LunarLanderContinuous-v3").reset(seed=s)[0] for s in range(5)])
    h = hidden_layers(t, batch, 2)
    expected = np.tanh((h @ t["layers.2.weight"] + t["layers.2.bias"])[:, :2])
    policy = lunarlab.load_policy(seed_dir)
    actions = policy(batch)
    assert actions.shape == (5, 2) and actions.dtype == np.float32
    assert gym.spaces.Box(-1, 1, (2,)).contains(actions[0])
    np.testing.assert_allclose(actions, expected, rtol=1e-5, atol=1e-5)
    assert np.array_equal(policy(batch[0]), actions[0])
    with pytest.raises(ValueError, match="continuous action space"):
        policy.q_values(batch)
