"""lunarlab: gymnasium's ``LunarLander-v3`` in Rust, for Python.

``import lunarlab`` registers ``lunarlab/LunarLander-v3`` (and
``lunarlab/LunarLanderContinuous-v3``) with gymnasium::

    import gymnasium as gym
    import lunarlab

    env = gym.make("lunarlab/LunarLander-v3")          # same episodes as gymnasium's
    envs = gym.make_vec("lunarlab/LunarLander-v3", num_envs=16,
                        vectorization_mode="vector_entry_point")

Training, evaluation and the paper's reproduction, as the command line does
them (the same run folders, byte for byte)::

    run = lunarlab.train("dqn", seeds=range(3), out="runs/dqn")
    run.episodes()                         # a DataFrame with pandas installed
    lunarlab.evaluate(run, episodes=200)   # the paper's four metrics, with intervals
    lunarlab.reproduce("quick", out="report")

Also here: :func:`heuristic_action` (gymnasium's landing controller),
:func:`load_policy` (an agent trained by ``lunarlab train``),
:func:`open_run` (any run folder), and demonstrations from any teacher:
:func:`record_demos`, :func:`convert_minari` (a Minari dataset) and
:func:`training_seeds` (``lunarlab.train(..., demos=PATH)`` trains on them).
"""

from __future__ import annotations

import gymnasium

from lunarlab._lunarlab import Policy, __version__, heuristic_action, load_policy
from lunarlab.env import LunarLanderEnv
from lunarlab.demos import convert_minari, record_demos, training_seeds
from lunarlab.errors import InvalidAction, InvalidConfig, InvalidDemos, MissingDependency
from lunarlab.runs import Evaluation, Interval, Report, Run, open_run, reproduce, train
from lunarlab.scoring import compare, evaluate
from lunarlab.vector import LunarLanderVectorEnv

__all__ = [
    "Evaluation",
    "Interval",
    "InvalidAction",
    "InvalidConfig",
    "InvalidDemos",
    "LunarLanderEnv",
    "LunarLanderVectorEnv",
    "MissingDependency",
    "Policy",
    "Report",
    "Run",
    "__version__",
    "compare",
    "convert_minari",
    "evaluate",
    "heuristic_action",
    "load_policy",
    "open_run",
    "record_demos",
    "reproduce",
    "train",
    "training_seeds",
]

ENV_ID = "lunarlab/LunarLander-v3"
CONTINUOUS_ENV_ID = "lunarlab/LunarLanderContinuous-v3"

for _id, _kwargs in ((ENV_ID, {}), (CONTINUOUS_ENV_ID, {"continuous": True})):
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point="lunarlab.env:LunarLanderEnv",
            vector_entry_point="lunarlab.vector:LunarLanderVectorEnv",
            kwargs=_kwargs,
            max_episode_steps=1000,
            reward_threshold=200,
        )
