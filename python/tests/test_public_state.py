"""Gymnasium's public attributes on lunarlab's unwrapped env, side by side
with gymnasium's own env at every step: equal (as Python floats, so to the
bit) until the first ground contact, on recorded and live episodes; after it
the bodies are checked against lunarlab's own observation, which the
conformance tests bound."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.box2d.lunar_lander import heuristic as gymnasium_heuristic

import lunarlab  # noqa: F401 (registers lunarlab/LunarLander-v3)
from conftest import env_kwargs, recorded_episodes

W, H = 20.0, 400 / 30


def body(b: Any) -> tuple[float, ...]:
    return (
        b.position[0],
        b.position[1],
        b.position.x,
        b.position.y,
        b.angle,
        b.linearVelocity[0],
        b.linearVelocity.y,
        b.angularVelocity,
    )


def public(env: Any, wind: bool) -> dict[str, Any]:
    """The attributes issue 22 lists, read the same way off either env."""
    state = {
        name: getattr(env, name)
        for name in ("game_over", "prev_shaping", "helipad_x1", "helipad_x2", "helipad_y")
    }
    if wind:
        state["wind_idx"] = int(env.wind_idx)
        state["torque_idx"] = int(env.torque_idx)
    state["lander"] = body(env.lander)
    state["legs"] = [body(leg) + (leg.ground_contact,) for leg in env.legs]
    return state


def terrain(env: Any) -> tuple[list[float], list[float]]:
    """chunk_x, smooth_y: read off gymnasium's sky_polys, or lunarlab's terrain."""
    if hasattr(env, "terrain_x"):
        return list(env.terrain_x), list(env.terrain_y)
    polys = env.sky_polys
    return [p[0][0] for p in polys] + [polys[-1][1][0]], [p[0][1] for p in polys] + [
        polys[-1][1][1]
    ]


def consistent(env: Any, obs: np.ndarray) -> None:
    """The bodies give back lunarlab's own observation (after contact too)."""
    (x, y), angle, (vx, vy), omega = env._public_state()["bodies"][0]
    expected = [
        (x - W / 2) / (W / 2),
        (y - (H / 4 + 18 / 30)) / (H / 2),
        vx * (W / 2) / 50,
        vy * (H / 2) / 50,
        angle,
        20 * omega / 50,
        1.0 if env.legs[0].ground_contact else 0.0,
        1.0 if env.legs[1].ground_contact else 0.0,
    ]
    assert np.asarray(expected).astype(np.float32).tobytes() == obs.tobytes()


def side_by_side(
    kwargs: dict[str, Any], seed: int, actions: Any, max_steps: int = 1000
) -> int:
    """Steps both envs; returns how many steps were compared exactly."""
    theirs = gym.make("LunarLander-v3", max_episode_steps=max_steps, **kwargs)
    ours = gym.make("lunarlab/LunarLander-v3", max_episode_steps=max_steps, **kwargs)
    obs_t, _ = theirs.reset(seed=seed)
    obs_o, _ = ours.reset(seed=seed)
    wind = kwargs.get("enable_wind", False)
    t_env, o_env = theirs.unwrapped, ours.unwrapped
    assert terrain(o_env) == terrain(t_env)
    exact = 0
    in_contact = False
    for t in range(max_steps + 1):
        in_contact = in_contact or bool(obs_t[6] or obs_t[7] or t_env.game_over)
        if not in_contact:
            assert public(o_env, wind) == public(t_env, wind), f"seed {seed} step {t}"
            exact += 1
        consistent(o_env, obs_o)
        if t == max_steps:
            break
        # After contact only lunarlab's own consistency is checked, so
        # gymnasium's env is no longer stepped (its physics differ there).
        action = actions(o_env, obs_o, t) if in_contact else actions(t_env, obs_t, t)
        if action is None:
            break
        obs_o, _, term_o, trunc_o, _ = ours.step(action)
        if in_contact:
            if term_o or trunc_o:
                break
            continue
        obs_t, _, term_t, trunc_t, _ = theirs.step(action)
        if term_o or trunc_o or term_t or trunc_t:
            if not (obs_t[6] or obs_t[7] or t_env.game_over):
                assert public(o_env, wind) == public(t_env, wind), f"seed {seed} end"
            consistent(o_env, obs_o)
            break
    return exact


def test_recorded_episodes_public_state() -> None:
    exact = 0
    for ep in recorded_episodes():
        recorded = ep["actions"]

        def actions(env: Any, obs: np.ndarray, t: int, recorded: Any = recorded, ep: Any = ep) -> Any:
            if t >= len(recorded):
                return None
            a = recorded[t]
            return np.asarray(a, dtype=np.float32) if ep["continuous"] else int(a)

        exact += side_by_side(env_kwargs(ep), ep["seed"], actions, ep["max_episode_steps"])
    assert exact > 10_000


@pytest.mark.parametrize("continuous", [False, True])
@pytest.mark.parametrize("wind", [False, True])
def test_live_heuristic_public_state(continuous: bool, wind: bool) -> None:
    kwargs = {"continuous": continuous, "enable_wind": wind}
    for seed in range(4):
        exact = side_by_side(kwargs, seed, lambda env, obs, t: gymnasium_heuristic(env, obs))
        assert exact > 20


def test_live_random_public_state_with_wind() -> None:
    space = gym.make("LunarLander-v3").action_space
    space.seed(5)
    for seed in range(3):
        side_by_side({"enable_wind": True}, seed, lambda env, obs, t: space.sample())


def test_before_reset_and_not_provided() -> None:
    theirs = gym.make("LunarLander-v3").unwrapped
    ours = gym.make("lunarlab/LunarLander-v3").unwrapped
    assert ours.lander is None and theirs.lander is None
    for name in ("wind_idx", "game_over", "prev_shaping", "helipad_y", "legs", "terrain_x"):
        with pytest.raises(AttributeError, match="before the first reset"):
            getattr(ours, name)
    ours.reset(seed=0)
    theirs.reset(seed=0)
    for name in ("wind_idx", "torque_idx"):
        assert not hasattr(theirs, name)
        with pytest.raises(AttributeError, match="only with enable_wind=True"):
            getattr(ours, name)
    assert isinstance(ours.prev_shaping, float) and math.isfinite(ours.prev_shaping)
    for name in ("world", "moon", "particles", "sky_polys", "drawlist"):
        assert hasattr(theirs, name)
        with pytest.raises(AttributeError, match=f"no Box2D '{name}'.*instead"):
            getattr(ours, name)
    with pytest.raises(AttributeError, match="read-only views"):
        ours.lander.fixtures  # noqa: B018
    with pytest.raises(AttributeError):
        ours.lander.angle = 1.0  # type: ignore[misc]
    with pytest.raises(AttributeError):
        ours.game_over = True
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        ours.nonsense  # noqa: B018
    # A view is live: it follows the env's steps.
    lander = ours.lander
    before = lander.position
    ours.step(0)
    assert lander.position != before and lander.position == ours.lander.position
