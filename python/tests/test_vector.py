"""`gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`: lunarlab's
VectorEnv, step for step the same as gymnasium's SyncVectorEnv."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv

import lunarlab

ID = "lunarlab/LunarLander-v3"


def make(num_envs: int, **kwargs: Any) -> lunarlab.LunarLanderVectorEnv:
    env = gym.make_vec(ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(env, lunarlab.LunarLanderVectorEnv)
    return env


def sync(env_id: str, num_envs: int, mode: AutoresetMode, **kwargs: Any) -> SyncVectorEnv:
    return gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode}, **kwargs,
    )


def assert_same_infos(ours: dict[str, Any], theirs: dict[str, Any]) -> None:
    assert ours.keys() == theirs.keys()
    for key in ours:
        if key == "final_obs":
            assert [None if o is None else o.tobytes() for o in ours[key]] == [
                None if o is None else o.tobytes() for o in theirs[key]
            ]
        elif isinstance(ours[key], dict):
            assert_same_infos(ours[key], theirs[key])
        else:
            assert ours[key].dtype == theirs[key].dtype
            assert np.array_equal(ours[key], theirs[key])


def test_spaces_metadata_and_type() -> None:
    env = make(3)
    theirs = sync("LunarLander-v3", 3, AutoresetMode.NEXT_STEP)
    assert isinstance(env, VectorEnv)
    assert env.num_envs == 3
    assert env.single_observation_space == theirs.single_observation_space
    assert env.single_action_space == theirs.single_action_space
    assert env.observation_space == theirs.observation_space
    assert env.action_space == theirs.action_space
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert make(2, autoreset_mode=AutoresetMode.SAME_STEP).metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert env.spec is not None and env.spec.id == ID
    continuous = make(2, continuous=True)
    assert continuous.action_space == gym.spaces.Box(-1, 1, (2, 2), dtype=np.float32)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("continuous", [False, True])
def test_equals_sync_vector_env_step_for_step(mode: AutoresetMode, threads: int, continuous: bool) -> None:
    """Against SyncVectorEnv over lunarlab's single envs: every step, every
    episode, autoresets included, must be identical, bit for bit."""
    n = 5
    ours = make(n, autoreset_mode=mode, num_threads=threads, continuous=continuous)
    theirs = sync(ID, n, mode, continuous=continuous)
    obs_o, info_o = ours.reset(seed=11)
    obs_t, info_t = theirs.reset(seed=11)
    assert obs_o.tobytes() == obs_t.tobytes() and info_o == info_t == {}
    theirs.action_space.seed(3)
    episodes_ended = 0
    for t in range(400):
        actions = theirs.action_space.sample()
        result_o = ours.step(actions)
        result_t = theirs.step(actions)
        for got, want in zip(result_o[:4], result_t[:4]):
            assert got.dtype == want.dtype and got.shape == want.shape
            assert got.tobytes() == want.tobytes(), f"step {t}"
        assert_same_infos(result_o[4], result_t[4])
        episodes_ended += int(np.sum(result_t[2] | result_t[3]))
    assert episodes_ended >= 5


def test_matches_gymnasiums_own_envs_until_contact() -> None:
    """Against SyncVectorEnv over gymnasium's Box2D envs: every copy's first
    episode is bit-identical until its first ground contact."""
    n = 4
    ours = make(n)
    theirs = sync("LunarLander-v3", n, AutoresetMode.NEXT_STEP)
    obs_o, _ = ours.reset(seed=100)
    obs_t, _ = theirs.reset(seed=100)
    assert obs_o.tobytes() == obs_t.tobytes()
    live = np.ones(n, dtype=bool)
    for _ in range(1000):
        actions = lunarlab.heuristic_action(obs_t)
        obs_o, rew_o, term_o, trunc_o, _ = ours.step(actions)
        obs_t, rew_t, term_t, trunc_t, _ = theirs.step(actions)
        live &= (obs_t[:, 6] == 0) & (obs_t[:, 7] == 0) & ~term_t
        if not live.any():
            break
        assert obs_o[live].tobytes() == obs_t[live].tobytes()
        assert rew_o[live].tobytes() == rew_t[live].tobytes()
    assert not live.any()


def test_reset_seeds_copy_i_with_seed_plus_i() -> None:
    env = make(3)
    obs, _ = env.reset(seed=7)
    for i in range(3):
        single, _ = gym.make(ID).reset(seed=7 + i)
        assert obs[i].tobytes() == single.tobytes()
    obs, _ = env.reset(seed=[1, None, 5])
    assert obs[0].tobytes() == gym.make(ID).reset(seed=1)[0].tobytes()
    assert obs[2].tobytes() == gym.make(ID).reset(seed=5)[0].tobytes()
    with pytest.raises(ValueError, match="length must match num_envs=3"):
        env.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="invalid seed"):
        env.reset(seed=[1, -2, 3])


def test_copy_false_fills_the_same_arrays_in_place() -> None:
    env = make(4, copy=False)
    obs0, _ = env.reset(seed=0)
    obs1, rew1, *_ = env.step(np.zeros(4, dtype=np.int64))
    obs2, rew2, *_ = env.step(np.zeros(4, dtype=np.int64))
    assert obs1 is obs2 and rew1 is rew2 and obs0 is obs1
    fresh = make(4)
    fresh.reset(seed=0)
    a, *_ = fresh.step(np.zeros(4, dtype=np.int64))
    b, *_ = fresh.step(np.zeros(4, dtype=np.int64))
    assert not np.shares_memory(a, b)


def test_reset_mask_and_disabled_autoreset() -> None:
    n = 3
    ours = make(n, autoreset_mode=AutoresetMode.DISABLED)
    theirs = sync(ID, n, AutoresetMode.DISABLED)
    ours.reset(seed=0)
    theirs.reset(seed=0)
    noop = np.zeros(n, dtype=np.int64)
    for _ in range(1000):
        obs_o, _, term_o, trunc_o, _ = ours.step(noop)
        obs_t, _, term_t, trunc_t, _ = theirs.step(noop)
        assert obs_o.tobytes() == obs_t.tobytes()
        done = term_t | trunc_t
        if done.any():
            break
    assert done.any()
    with pytest.raises(gym.error.ResetNeeded, match="autoreset is disabled"):
        ours.step(noop)
    obs_o, _ = ours.reset(seed=[9] * n, options={"reset_mask": done})
    obs_t, _ = theirs.reset(seed=[9] * n, options={"reset_mask": done})
    assert obs_o.tobytes() == obs_t.tobytes()
    with pytest.raises(ValueError, match="at least one True"):
        ours.reset(options={"reset_mask": np.zeros(n, dtype=bool)})
    with pytest.raises(TypeError, match="dtype=np.bool_"):
        ours.reset(options={"reset_mask": np.ones(n, dtype=int)})


@pytest.mark.parametrize(
    "actions,message",
    [
        (np.array([0, 1, 4]), "invalid action 4"),
        (np.array([0, 1]), r"shape \(3,\)"),
        (np.array([0.0, 1.0, 2.0]), "must be integers"),
        ("abc", "must be integers"),
    ],
)
def test_bad_discrete_batches_are_refused(actions: object, message: str) -> None:
    env = make(3)
    env.reset(seed=0)
    with pytest.raises(lunarlab.InvalidAction, match=message):
        env.step(actions)


def test_bad_continuous_batches_are_refused() -> None:
    env = make(2, continuous=True)
    env.reset(seed=0)
    with pytest.raises(lunarlab.InvalidAction, match="finite"):
        env.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(lunarlab.InvalidAction, match=r"shape \(2, 2\)"):
        env.step(np.zeros((2, 3)))


def test_bad_construction_is_refused() -> None:
    with pytest.raises(ValueError, match="num_envs"):
        make(0)
    with pytest.raises(lunarlab.InvalidConfig, match="gravity"):
        make(2, gravity=5.0)
    with pytest.raises(ValueError, match="num_threads"):
        make(2, num_threads=0)
    with pytest.raises(gym.error.ResetNeeded):
        make(2).step(np.zeros(2, dtype=np.int64))


def test_render_and_close() -> None:
    env = make(2, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([2, 0]))
    frames = env.render()
    assert len(frames) == 2 and all(f.shape == (400, 600, 3) and f.dtype == np.uint8 for f in frames)
    single = gym.make(ID, render_mode="rgb_array")
    single.reset(seed=0)
    single.step(2)
    assert np.array_equal(frames[0], single.render())
    env.close()
    with pytest.raises(gym.error.ClosedEnvironmentError):
        env.step(np.zeros(2, dtype=np.int64))
