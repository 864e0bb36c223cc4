"""Anyone's policy scored by the paper's metrics: `lunarlab.evaluate` on a
policy or a list of policies flies the held-out episodes through the vector
env and gives the Evaluation a run gives, bit for bit for a run's own
agents; SB3's `predict`, batched and per-observation callables all fit."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import lunarlab

EPISODES = 12


@pytest.fixture(scope="module")
def dqn_run(tmp_path_factory: pytest.TempPathFactory) -> lunarlab.Run:
    out = tmp_path_factory.mktemp("runs") / "dqn"
    return lunarlab.train("dqn", seeds="0..2", out=out, protocol="lunarlab",
                          config={"stop": {"env_steps": 1500}, "validation": {"every": 3, "episodes": 2}},
                          eval_episodes=EPISODES, progress=False)


def metrics(evaluation: lunarlab.Evaluation) -> dict[str, tuple[float, ...]]:
    return {name: (m.mean, m.low, m.high, m.iqm, m.iqm_low, m.iqm_high, m.n)
            for name, m in evaluation.metrics.items()}


def test_a_runs_own_agents_score_as_the_run_does(dqn_run: lunarlab.Run) -> None:
    recorded = lunarlab.evaluate(dqn_run, episodes=EPISODES, seed_offset=5)
    policies = [dqn_run.policy(seed) for seed in (0, 1)]
    flown = lunarlab.evaluate(policies, episodes=EPISODES, seed_offset=5)
    assert metrics(flown) == metrics(recorded)
    assert flown.episodes_per_seed == EPISODES and flown.first_seed == 2**40 + 5
    # One policy alone is one seed: no interval.
    alone = lunarlab.evaluate(policies[0], episodes=EPISODES, seed_offset=5)
    assert alone.metrics["average_score"].n == 1
    table = lunarlab.compare({"flown": flown, "run": dqn_run})
    assert len(table) == 2


class Predictor:
    """SB3's convention: predict(obs, deterministic=True) -> (actions, state)."""

    def __init__(self, continuous: bool) -> None:
        self.continuous = continuous
        self.deterministic: list[bool] = []

    def predict(self, obs: np.ndarray, deterministic: bool = False) -> tuple[np.ndarray, None]:
        self.deterministic.append(deterministic)
        return lunarlab.heuristic_action(obs, continuous=self.continuous), None


@pytest.mark.parametrize("continuous", [False, True])
def test_predict_batched_and_per_observation_policies_agree(continuous: bool) -> None:
    def per_observation(obs: np.ndarray) -> Any:
        assert obs.shape == (8,)
        return lunarlab.heuristic_action(obs, continuous=continuous)

    def batched(obs: np.ndarray) -> np.ndarray:
        return lunarlab.heuristic_action(obs, continuous=continuous)

    predictor = Predictor(continuous)
    kinds = [predictor, batched, per_observation]
    results = [metrics(lunarlab.evaluate([p, p], episodes=EPISODES, continuous=continuous)) for p in kinds]
    assert results[0] == results[1] == results[2]
    assert set(predictor.deterministic) == {True}
    forced = lunarlab.evaluate(per_observation, episodes=EPISODES, continuous=continuous, batched=False)
    assert metrics(forced)["average_score"][0] == results[0]["average_score"][0]
    # The controller lands: the metrics are the paper's, not noise.
    assert results[0]["probability_of_success"][0] >= 0.6
    assert results[0]["average_fuel"][0] > 0


def test_the_controller_scores_as_it_flies_in_lunarlabs_env() -> None:
    """Episode by episode, the same return and fuel as gymnasium's
    controller flown in lunarlab's single env."""
    env = lunarlab.LunarLanderEnv()
    scores, fuels = [], []
    for i in range(EPISODES):
        obs, _ = env.reset(seed=2**40 + i)
        total, fuel, done = 0.0, 0, False
        while not done:
            action = lunarlab.heuristic_action(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            fuel += int(action != 0)
            done = terminated or truncated
        scores.append(total)
        fuels.append(fuel)
    one = lunarlab.evaluate(lunarlab.heuristic_action, episodes=EPISODES)
    assert one.metrics["average_score"].mean == pytest.approx(np.mean(scores), abs=1e-9)
    assert one.metrics["average_fuel"].mean == np.mean(fuels)


def test_bad_policies_are_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(lunarlab.InvalidConfig, match="predict"):
        lunarlab.evaluate(42)
    with pytest.raises(lunarlab.InvalidAction, match="shape"):
        lunarlab.evaluate(lambda obs: np.zeros((len(obs), 3), dtype=np.int64), episodes=2, batched=True)
    with pytest.raises(lunarlab.InvalidAction, match="integers"):
        lunarlab.evaluate(lambda obs: np.zeros(len(obs)), episodes=2, batched=True)
    with pytest.raises(lunarlab.InvalidAction, match="invalid action 7"):
        lunarlab.evaluate(lambda obs: np.full(len(obs), 7), episodes=2, batched=True)
    with pytest.raises(lunarlab.InvalidConfig, match="episodes"):
        lunarlab.evaluate(lunarlab.heuristic_action, episodes=0)
    with pytest.raises(lunarlab.InvalidConfig, match="epsilon"):
        lunarlab.evaluate(lunarlab.heuristic_action, epsilon=0.1)
    with pytest.raises(lunarlab.InvalidConfig, match="at least one policy"):
        lunarlab.evaluate([])
