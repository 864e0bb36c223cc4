"""lunarlab: gymnasium's ``LunarLander-v3`` in Rust, for Python.

``import lunarlab`` registers ``lunarlab/LunarLander-v3`` (and
``lunarlab/LunarLanderContinuous-v3``) with gymnasium::

    import gymnasium as gym
    import lunarlab

    env = gym.make("lunarlab/LunarLander-v3")          # same episodes as gymnasium's
    envs = gym.make_vec("lunarlab/LunarLander-v3", num_envs=16,
                        vectorization_mode="vector_entry_point")

Also here: :func:`heuristic_action` (gymnasium's landing controller) and
:func:`load_policy` (an agent trained by ``lunarlab train``).
"""

from __future__ import annotations

import gymnasium

from lunarlab._lunarlab import Policy, __version__, heuristic_action, load_policy
from lunarlab.env import LunarLanderEnv
from lunarlab.errors import InvalidAction, InvalidConfig
from lunarlab.vector import LunarLanderVectorEnv

__all__ = [
    "InvalidAction",
    "InvalidConfig",
    "LunarLanderEnv",
    "LunarLanderVectorEnv",
    "Policy",
    "__version__",
    "heuristic_action",
    "load_policy",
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
