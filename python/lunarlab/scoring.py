"""Anyone's policy scored by the paper's four metrics, on the held-out
episodes lunarlab's own runs are evaluated on, with the same intervals::

    import lunarlab
    from stable_baselines3 import DQN

    model = DQN.load("dqn_lander")              # trained on lunarlab/LunarLander-v3
    theirs = lunarlab.evaluate(model)           # or [model_seed0, model_seed1, ...]
    ours = lunarlab.evaluate(lunarlab.open_run("runs/dqn"))
    lunarlab.compare({"SB3 DQN": theirs, "lunarlab dqn": ours})

A policy is anything with SB3's ``predict(obs, deterministic=True)``, a
callable taking a batch of observations ``(N, 8)`` to ``N`` actions, or a
callable taking one observation to one action (``batched`` says which when
telling them apart by a trial call is not wanted). A list of policies is
one per training seed, so that the intervals across them mean what they
mean for a run's seeds.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from lunarlab import _lunarlab
from lunarlab.errors import InvalidAction, InvalidConfig
from lunarlab.runs import METRICS, Evaluation, PathLike, Run, evaluate_run, table
from lunarlab.vector import LunarLanderVectorEnv

#: The reset seed of the first held-out episode (``lunarlab eval``'s).
EVAL_SEED_BASE = 2**40
#: Episodes flown at once, one copy of the env each.
BATCH = 100

Actor = Callable[[np.ndarray], np.ndarray]


def evaluate(
    target: Run | PathLike | Any,
    *,
    episodes: int = 100,
    seed_offset: int = 0,
    epsilon: float = 0.0,
    continuous: bool | None = None,
    batched: bool | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
) -> Evaluation:
    """The paper's four metrics on ``episodes`` held-out episodes, reset
    seeds 2^40 + ``seed_offset`` on, per seed and across seeds.

    ``target`` is a run (or its folder: every seed's agent, as ``lunarlab
    eval``, recorded in its eval.json; ``epsilon`` for tabular agents), or
    a policy or a list of policies, one per training seed, flown through
    the vector env. For policies, the env is ``env_kwargs`` (default: a
    lunarlab policy's own, else gymnasium's defaults) with ``continuous``
    (default: from a Box ``action_space``, as SB3's models have);
    ``batched`` says whether a callable takes a batch (default: tried once
    on one)."""
    if isinstance(target, (Run, str, os.PathLike)):
        return evaluate_run(target, episodes=episodes, seed_offset=seed_offset, epsilon=epsilon)
    if epsilon != 0.0:
        raise InvalidConfig(f"epsilon = {epsilon} is out of range for a policy; allowed: 0 (policies act as they are)")
    policies = list(target) if isinstance(target, (list, tuple)) else [target]
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise InvalidConfig(f"episodes = {episodes!r} is out of range; allowed: at least 1")
    if isinstance(seed_offset, bool) or not isinstance(seed_offset, int) or not 0 <= seed_offset < 2**64 - 2**40:
        raise InvalidConfig(f"seed_offset = {seed_offset!r} is out of range; allowed: 0 to 2^64 - 2^40 - 1")
    return evaluate_policies(
        policies, episodes=episodes, seed_offset=seed_offset, continuous=continuous, batched=batched,
        env_kwargs=env_kwargs,
    )


def evaluate_policies(
    policies: Sequence[Any],
    *,
    episodes: int,
    seed_offset: int,
    continuous: bool | None,
    batched: bool | None,
    env_kwargs: Mapping[str, Any] | None,
) -> Evaluation:
    """The :class:`Evaluation` of ``policies``, policy ``i`` standing where a
    run's seed ``i`` does, each flying ``episodes`` held-out episodes from
    reset seed 2^40 + ``seed_offset``."""
    if not policies:
        raise InvalidConfig("policies = [] is out of range; allowed: at least one policy")
    kwargs = dict(env_kwargs) if env_kwargs is not None else _env_of(policies[0])
    if continuous is not None:
        kwargs["continuous"] = continuous
    kwargs.setdefault("continuous", _continuous_of(policies[0]))
    first = EVAL_SEED_BASE + seed_offset
    flown = [_fly(_actor(p, batched, bool(kwargs["continuous"])), episodes, first, kwargs) for p in policies]
    report = json.loads(_lunarlab.evaluation_of_episodes(flown, first_seed=first))
    return Evaluation._of(report, [(s["seed"], s["metrics"]) for s in report["per_seed"]])


def compare(evaluations: Mapping[str, Evaluation | Run]) -> Any:
    """One row per labelled evaluation (a run stands for its recorded
    evaluation): the number of seeds, then each metric's mean across seeds
    and its 95% interval; a DataFrame with pandas, a numpy structured array
    without."""
    rows = []
    for label, evaluation in evaluations.items():
        if isinstance(evaluation, Run):
            evaluation = evaluation.evaluation()
        row: dict[str, Any] = {"agent": label, "seeds": next(iter(evaluation.metrics.values())).n}
        for name in METRICS:
            m = evaluation.metrics[name]
            row[name] = m.mean
            row[f"{name}_low"] = m.low
            row[f"{name}_high"] = m.high
        rows.append(row)
    return table(rows)


def _env_of(policy: Any) -> dict[str, Any]:
    """The env a lunarlab policy was trained in (others: the default one)."""
    kwargs = getattr(policy, "env_kwargs", None)
    return dict(kwargs) if isinstance(kwargs, Mapping) else {}


def _continuous_of(policy: Any) -> bool:
    """Whether a policy's action space is a Box (SB3's ``action_space``)."""
    space = getattr(policy, "action_space", None)
    return space is not None and type(space).__name__ == "Box"


def _actor(policy: Any, batched: bool | None, continuous: bool) -> Actor:
    """A policy as a function of a batch of observations."""
    predict = getattr(policy, "predict", None)
    if callable(predict):
        return lambda obs: np.asarray(predict(obs, deterministic=True)[0])
    if not callable(policy):
        raise InvalidConfig(
            f"a policy must have predict(obs, deterministic=True) or be callable; got {type(policy).__name__}"
        )
    one_by_one: Actor = lambda obs: np.stack([np.asarray(policy(o)) for o in obs])  # noqa: E731
    whole: Actor = lambda obs: np.asarray(policy(obs))  # noqa: E731
    if batched is not None:
        return whole if batched else one_by_one
    chosen: list[Actor] = []

    def probe(obs: np.ndarray) -> np.ndarray:
        if not chosen:
            shape = (len(obs), 2) if continuous else (len(obs),)
            try:
                out = whole(obs)
            except Exception:  # a per-observation callable may fail on a batch
                out = None
            chosen.append(whole if out is not None and out.shape == shape else one_by_one)
            if chosen[0] is whole:
                return out  # type: ignore[return-value]
        return chosen[0](obs)

    return probe


def _fly(act: Actor, episodes: int, first: int, kwargs: Mapping[str, Any]) -> list[tuple[float, int, int, int, int, float]]:
    """Each held-out episode's return, length, steps firing any engine, the
    main one and a side one, and last reward, flown ``BATCH`` at a time."""
    continuous = bool(kwargs.get("continuous", False))
    flown = []
    for start in range(0, episodes, BATCH):
        n = min(BATCH, episodes - start)
        env = LunarLanderVectorEnv(n, **kwargs)
        try:
            obs, _ = env.reset(seed=[first + start + i for i in range(n)])
            score = np.zeros(n)
            counts = np.zeros((4, n), dtype=np.int64)  # length, fuel, main, side
            last = np.zeros(n)
            done = np.zeros(n, dtype=bool)
            while not done.all():
                actions = _checked(act(obs), n, continuous)
                obs, rewards, terminated, truncated, _ = env.step(actions)
                live = ~done
                main, side = _engines(actions, continuous)
                score[live] += rewards[live]
                last[live] = rewards[live]
                counts[:, live] += np.stack([np.ones(n, dtype=bool), main | side, main, side])[:, live]
                done |= terminated | truncated
        finally:
            env.close()
        flown += [
            (float(score[i]), int(counts[0, i]), int(counts[1, i]), int(counts[2, i]), int(counts[3, i]), float(last[i]))
            for i in range(n)
        ]
    return flown


def _checked(actions: np.ndarray, n: int, continuous: bool) -> np.ndarray:
    """The policy's actions for ``n`` observations, or a clear error."""
    shape = (n, 2) if continuous else (n,)
    if actions.shape != shape:
        raise InvalidAction(f"the policy gave actions of shape {actions.shape} for {n} observations; expected {shape}")
    if continuous:
        return actions  # the env widens float32 exactly and takes float64 as given
    if actions.dtype.kind not in "iu":
        raise InvalidAction(f"discrete actions must be integers, got an array of {actions.dtype}")
    return actions.astype(np.int64)


def _engines(actions: np.ndarray, continuous: bool) -> tuple[np.ndarray, np.ndarray]:
    """Which engines each action fires, as the env decides it."""
    if continuous:
        a = np.clip(actions.astype(np.float64), -1.0, 1.0)
        return a[:, 0] > 0.0, np.abs(a[:, 1]) > 0.5
    return actions == 2, (actions == 1) | (actions == 3)
