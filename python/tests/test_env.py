"""`lunarlab/LunarLander-v3` is gymnasium's `Env`: registration, spaces,
reset/step results, the TimeLimit, rendering, errors, check_env."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lunarlab
from conftest import env_kwargs, recorded_episodes


@pytest.mark.parametrize("continuous", [False, True])
def test_spaces_and_metadata_are_gymnasiums(continuous: bool) -> None:
    theirs = gym.make("LunarLander-v3", continuous=continuous)
    ours = gym.make("lunarlab/LunarLander-v3", continuous=continuous)
    assert ours.observation_space == theirs.observation_space
    assert ours.observation_space.dtype == np.float32
    assert ours.action_space == theirs.action_space
    assert ours.spec is not None and ours.spec.max_episode_steps == 1000
    assert ours.spec.reward_threshold == theirs.spec.reward_threshold == 200
    assert ours.metadata["render_fps"] == theirs.metadata["render_fps"] == 50
    assert isinstance(ours.unwrapped, gym.Env)
    assert isinstance(ours.unwrapped, lunarlab.LunarLanderEnv)


def test_continuous_id_and_module_syntax() -> None:
    env = gym.make("lunarlab/LunarLanderContinuous-v3")
    assert env.action_space == gym.spaces.Box(-1, 1, (2,), dtype=np.float32)
    assert gym.make("lunarlab:lunarlab/LunarLander-v3").action_space == gym.spaces.Discrete(4)


@pytest.mark.parametrize("kwargs", [{}, {"continuous": True}, {"render_mode": "rgb_array"}])
def test_check_env_passes(kwargs: dict[str, object]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("lunarlab/LunarLander-v3", **kwargs).unwrapped)


def test_reset_and_step_return_what_gymnasium_returns() -> None:
    env = gym.make("lunarlab/LunarLander-v3")
    obs, info = env.reset(seed=3, options={"ignored": True})
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs.shape == (8,)
    assert info == {}
    obs2, reward, terminated, truncated, info = env.step(np.int64(2))
    assert obs2.dtype == np.float32 and type(reward) is float
    assert type(terminated) is bool and type(truncated) is bool and info == {}
    assert not np.shares_memory(obs, obs2)


def test_time_limit_truncates_at_1000_steps() -> None:
    # A recorded hovering episode that never touches the ground: replayed,
    # it is bit-identical throughout, so it must truncate exactly at 1000.
    hover = next(
        ep for ep in recorded_episodes()
        if ep["id"].startswith("hover") and ep["first_contact_step"] is None and not ep["continuous"]
    )
    env = gym.make("lunarlab/LunarLander-v3", **env_kwargs(hover))
    env.reset(seed=hover["seed"])
    flags = [env.step(a)[2:4] for a in hover["actions"]]
    assert flags == [(False, False)] * 999 + [(False, True)]
    # The raw environment has no limit of its own, as gymnasium's.
    raw = lunarlab.LunarLanderEnv(**env_kwargs(hover))
    raw.reset(seed=hover["seed"])
    assert not any(raw.step(a)[3] for a in hover["actions"] + [0])


def test_short_time_limit_from_make() -> None:
    env = gym.make("lunarlab/LunarLander-v3", max_episode_steps=5)
    env.reset(seed=0)
    flags = [env.step(0)[3] for _ in range(5)]
    assert flags == [False] * 4 + [True]


def test_rgb_array_frames_look_like_gymnasiums() -> None:
    theirs = gym.make("LunarLander-v3", render_mode="rgb_array")
    ours = gym.make("lunarlab/LunarLander-v3", render_mode="rgb_array")
    obs, _ = theirs.reset(seed=0)
    ours.reset(seed=0)
    agreement = []
    for t in range(60):
        frame_t, frame_o = theirs.render(), ours.render()
        assert frame_o.shape == frame_t.shape == (400, 600, 3) and frame_o.dtype == np.uint8
        if t % 10 == 0:
            agreement.append(float(np.mean(np.all(frame_o == frame_t, axis=2))))
        action = lunarlab.heuristic_action(obs)
        obs, *_ = theirs.step(action)
        ours.step(action)
    # Antialiased edges differ between pygame and tiny-skia; the scene does not.
    # Measured: 99.4% of pixels identical over the heuristic landing of seed 0.
    assert min(agreement) > 0.99, agreement


def test_render_without_mode_warns_and_returns_none() -> None:
    env = gym.make("lunarlab/LunarLander-v3")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="without specifying any render mode"):
        assert env.render() is None


def test_unsupported_render_mode_is_refused() -> None:
    with pytest.raises(ValueError, match='render_mode "ansi" is not supported'):
        lunarlab.LunarLanderEnv(render_mode="ansi")


@pytest.mark.parametrize(
    "action",
    [4, -1, 2**70, 1.0, 1.5, "2", None, np.array([1]), np.float32(2.0), [0, 1]],
)
def test_bad_discrete_actions_raise_and_leave_the_episode(action: object) -> None:
    env = gym.make("lunarlab/LunarLander-v3")
    env.reset(seed=0)
    with pytest.raises(lunarlab.InvalidAction, match="invalid action") as caught:
        env.step(action)
    assert isinstance(caught.value, gym.error.InvalidAction)
    assert isinstance(caught.value, ValueError)
    # Nothing moved: the next good step is the one a fresh episode takes.
    fresh = gym.make("lunarlab/LunarLander-v3")
    fresh.reset(seed=0)
    assert env.step(0)[0].tobytes() == fresh.step(0)[0].tobytes()


@pytest.mark.parametrize(
    "action,message",
    [
        (np.array([np.nan, 0.0], dtype=np.float32), "finite"),
        (np.array([0.0, np.inf]), "finite"),
        (np.zeros(3, dtype=np.float32), "two floats"),
        (np.zeros((1, 2)), "two floats"),
        (1, "two floats"),
        ("ab", "two floats"),
    ],
)
def test_bad_continuous_actions_raise(action: object, message: str) -> None:
    env = gym.make("lunarlab/LunarLanderContinuous-v3")
    env.reset(seed=0)
    with pytest.raises(lunarlab.InvalidAction, match=message):
        env.step(action)


def test_float64_continuous_actions_are_used_as_given() -> None:
    """Gymnasium computes with `action.astype(np.float64)`: a float64 action
    must not be rounded to float32 first."""
    theirs = gym.make("LunarLanderContinuous-v3")
    ours = gym.make("lunarlab/LunarLanderContinuous-v3")
    theirs.reset(seed=4)
    ours.reset(seed=4)
    for action in ([0.3, 0.7], (0.1, -0.6), np.array([0.123456789, -0.987654321])):
        assert ours.step(action)[0].tobytes() == theirs.step(np.asarray(action))[0].tobytes()


def test_gravity_out_of_range_is_refused_as_gymnasium_does() -> None:
    for gravity in (-12.0, 0.0, 1.0, float("nan")):
        with pytest.raises(AssertionError):
            gym.make("LunarLander-v3", gravity=gravity)
        with pytest.raises(lunarlab.InvalidConfig, match="gravity") as caught:
            gym.make("lunarlab/LunarLander-v3", gravity=gravity)
        assert isinstance(caught.value, (AssertionError, ValueError))


def test_wind_out_of_range_warns_with_gymnasiums_words() -> None:
    kwargs = {"enable_wind": True, "wind_power": 25.0, "turbulence_power": 3.0}
    with pytest.warns(UserWarning) as theirs:
        gym.make("LunarLander-v3", **kwargs)
    with pytest.warns(UserWarning) as ours:
        gym.make("lunarlab/LunarLander-v3", **kwargs)
    assert [str(w.message) for w in ours] == [str(w.message) for w in theirs]
    with pytest.raises(lunarlab.InvalidConfig, match="wind_power = NaN"):
        gym.make("lunarlab/LunarLander-v3", wind_power=float("nan"))


def test_step_out_of_order_raises_reset_needed() -> None:
    raw = lunarlab.LunarLanderEnv()
    with pytest.raises(gym.error.ResetNeeded, match="before reset"):
        raw.step(0)
    raw.reset(seed=0)
    while not raw.step(0)[2]:
        pass
    with pytest.raises(gym.error.ResetNeeded, match="episode is over"):
        raw.step(0)
    with pytest.raises(gym.error.ResetNeeded):
        gym.make("lunarlab/LunarLander-v3").step(0)


@pytest.mark.parametrize("seed", [-1, 1.5, "1", 2**64])
def test_bad_seeds_are_refused(seed: object) -> None:
    with pytest.raises(ValueError, match="invalid seed"):
        lunarlab.LunarLanderEnv().reset(seed=seed)


def test_pickle_rebuilds_from_constructor_arguments() -> None:
    env = lunarlab.LunarLanderEnv(continuous=True, gravity=-5.0, enable_wind=True)
    copy = pickle.loads(pickle.dumps(env))
    assert (copy.continuous, copy.gravity, copy.enable_wind) == (True, -5.0, True)
    assert copy.reset(seed=2)[0].tobytes() == env.reset(seed=2)[0].tobytes()
