"""lunarlab's Python env against gymnasium's `LunarLander-v3` itself.

Recorded: the 126 episodes of fixtures/gymnasium/episodes.jsonl.gz (gymnasium
1.4.0, pybox2d 2.3.10), replayed through `gymnasium.make`. Live: gymnasium's
own environment (installed from PyPI) stepped side by side with lunarlab's.

Tolerances, as in the Rust conformance test: before the first ground contact
every observation, reward and flag is bit-identical (Box2D 2.3.1 and pybox2d's
2.3.0 compute the same floats in free flight); after it the two Box2D versions
may round contact resolution differently, so only the episode's outcome is
compared, and it must agree in at least 95% of episodes.
"""

from __future__ import annotations

from typing import Any, Callable

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.box2d.lunar_lander import heuristic as gymnasium_heuristic

import lunarlab
from conftest import env_kwargs, recorded_episodes

SAME_OUTCOME = 0.95


def bits(obs: np.ndarray) -> bytes:
    assert obs.dtype == np.float32 and obs.shape == (8,)
    return obs.tobytes()


def outcome(obs: np.ndarray, reward: float, terminated: bool, truncated: bool) -> str:
    """The recording's words for how an episode ended."""
    if terminated:
        if reward == 100:
            return "landed"
        return "out_of_bounds" if abs(obs[0]) >= 1 else "crashed"
    return "truncated" if truncated else "unfinished"


def test_recorded_episodes_replay_bit_for_bit_until_contact() -> None:
    episodes = recorded_episodes()
    assert len(episodes) >= 100
    exact_steps = 0
    same = 0
    for ep in episodes:
        env = gym.make(
            "lunarlab/LunarLander-v3", max_episode_steps=ep["max_episode_steps"], **env_kwargs(ep)
        )
        obs, info = env.reset(seed=ep["seed"])
        assert info == {}
        assert bits(obs) == np.asarray(ep["obs"][0], dtype=np.float32).tobytes(), ep["id"]
        contact = ep["first_contact_step"] or len(ep["actions"]) + 1
        result = "unfinished"
        for t, recorded_action in enumerate(ep["actions"]):
            action = (
                np.asarray(recorded_action, dtype=np.float32)
                if ep["continuous"]
                else int(recorded_action)
            )
            obs, reward, terminated, truncated, info = env.step(action)
            if t + 1 < contact:
                where = f"{ep['id']} step {t + 1} (first contact at {contact})"
                assert bits(obs) == np.asarray(ep["obs"][t + 1], dtype=np.float32).tobytes(), where
                assert reward == ep["rewards"][t], where
                assert (terminated, truncated) == (ep["terminated"][t], ep["truncated"][t]), where
                assert info == {}
                exact_steps += 1
            if terminated or truncated:
                result = outcome(obs, reward, terminated, truncated)
                break
        same += result == ep["outcome"]
    assert exact_steps > 10_000
    assert same >= SAME_OUTCOME * len(episodes), f"same outcome in {same} of {len(episodes)}"


Policy = Callable[[Any, np.ndarray], Any]


def random_policy(seed: int, continuous: bool) -> Policy:
    space = gym.make("LunarLander-v3", continuous=continuous).action_space
    space.seed(seed)
    return lambda env, obs: space.sample()


def heuristic_policy(env: Any, obs: np.ndarray) -> Any:
    return gymnasium_heuristic(env.unwrapped, obs)


LIVE_CASES = [
    # (continuous, wind, policy name)
    (False, False, "heuristic"),
    (True, False, "heuristic"),
    (False, True, "heuristic"),
    (True, True, "random"),
    (False, False, "random"),
]


@pytest.mark.parametrize("continuous,wind,policy_name", LIVE_CASES)
def test_live_episodes_match_gymnasium(continuous: bool, wind: bool, policy_name: str) -> None:
    kwargs = {"continuous": continuous, "enable_wind": wind}
    seeds = range(12)
    same = 0
    for seed in seeds:
        theirs = gym.make("LunarLander-v3", **kwargs)
        ours = gym.make("lunarlab/LunarLander-v3", **kwargs)
        obs_t, _ = theirs.reset(seed=seed)
        obs_o, _ = ours.reset(seed=seed)
        assert bits(obs_o) == bits(obs_t)
        policy = heuristic_policy if policy_name == "heuristic" else random_policy(seed, continuous)
        in_contact = False
        end_t = end_o = None
        for t in range(1000):
            # Both are driven by gymnasium's env's observations, so the
            # actions are the same whatever happens after contact.
            action = policy(theirs, obs_t)
            if end_t is None:
                obs_t, rew_t, term_t, trunc_t, _ = theirs.step(action)
                if term_t or trunc_t:
                    end_t = outcome(obs_t, rew_t, term_t, trunc_t)
            if end_o is None:
                obs_o, rew_o, term_o, trunc_o, _ = ours.step(action)
                if term_o or trunc_o:
                    end_o = outcome(obs_o, rew_o, term_o, trunc_o)
            in_contact = in_contact or bool(obs_t[6] or obs_t[7] or term_t)
            if not in_contact:
                assert bits(obs_o) == bits(obs_t), f"seed {seed} step {t + 1}"
                assert rew_o == rew_t and (term_o, trunc_o) == (term_t, trunc_t)
            if end_t is not None and end_o is not None:
                break
        same += end_t == end_o
    # Small samples: allow one disagreement in 12 (>= 95% over all cases).
    assert same >= len(seeds) - 1, f"same outcome in {same} of {len(seeds)}"


def test_random_stream_is_gymnasiums() -> None:
    """`env.unwrapped.np_random` holds the state gymnasium's would hold."""
    theirs = gym.make("LunarLander-v3", enable_wind=True).unwrapped
    ours = gym.make("lunarlab/LunarLander-v3", enable_wind=True).unwrapped
    for seed in (0, 7, 2**40):
        theirs.reset(seed=seed)
        ours.reset(seed=seed)
        assert ours.np_random.bit_generator.state == theirs.np_random.bit_generator.state
        assert ours.np_random_seed == theirs.np_random_seed == seed
        for _ in range(5):
            theirs.step(0)
            ours.step(0)
        assert ours.np_random.bit_generator.state == theirs.np_random.bit_generator.state
        theirs.reset()
        ours.reset()
        assert ours.np_random.bit_generator.state == theirs.np_random.bit_generator.state
    # Assigning a generator, as gymnasium allows, steers the next reset.
    generator = np.random.default_rng(123)
    theirs.np_random = generator
    ours.np_random = np.random.default_rng(123)
    assert ours.np_random_seed == theirs.np_random_seed == -1
    assert bits(ours.reset()[0]) == bits(theirs.reset()[0])


def test_heuristic_action_is_gymnasiums() -> None:
    env = gym.make("LunarLander-v3")
    rng = np.random.default_rng(0)
    observations = [env.reset(seed=s)[0] for s in range(20)]
    observations += list(rng.uniform(-3, 3, size=(200, 8)).astype(np.float32))
    for obs in observations:
        assert lunarlab.heuristic_action(obs) == gymnasium_heuristic(env.unwrapped, obs)
        theirs = gymnasium_heuristic(gym.make("LunarLander-v3", continuous=True).unwrapped, obs)
        ours = lunarlab.heuristic_action(obs, continuous=True)
        assert ours.dtype == np.float32 and ours.shape == (2,)
        assert ours.tobytes() == np.asarray(theirs, dtype=np.float32).tobytes()
    batch = np.stack(observations)
    actions = lunarlab.heuristic_action(batch)
    assert actions.shape == (len(observations),) and actions.dtype == np.int64
    assert list(actions) == [lunarlab.heuristic_action(o) for o in observations]
    assert lunarlab.heuristic_action(batch, continuous=True).shape == (len(observations), 2)
    with pytest.raises(ValueError, match=r"shape \(8,\) or \(N, 8\)"):
        lunarlab.heuristic_action(np.zeros(7))
