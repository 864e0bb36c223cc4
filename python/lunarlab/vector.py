"""`LunarLanderVectorEnv`: N landers stepped in Rust on a thread pool."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from gymnasium.error import ClosedEnvironmentError
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from lunarlab._lunarlab import VectorLander
from lunarlab.env import FPS, action_space, observation_space, warn_config
from lunarlab.errors import InvalidAction


def usable_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class LunarLanderVectorEnv(VectorEnv):
    """``num_envs`` Lunar Landers as one ``gymnasium.vector.VectorEnv``.

    Made by ``gymnasium.make_vec("lunarlab/LunarLander-v3", num_envs=N,
    vectorization_mode="vector_entry_point", ...)``. Its episodes are those
    of gymnasium's ``SyncVectorEnv`` over the same environments: copy ``i``
    of ``reset(seed=s)`` is seeded with ``s + i``, and finished copies are
    reset as ``autoreset_mode`` says (``NEXT_STEP`` by default, as gymnasium).

    A step runs every copy in Rust on ``num_threads`` threads (default: one
    per usable core, at most one per copy) with the GIL released, writing
    straight into the numpy arrays it returns. With ``copy=True`` (the
    default, as in gymnasium) those arrays are new each step; with
    ``copy=False`` the same arrays are filled again on every step.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        render_mode: str | None = None,
        continuous: bool = False,
        gravity: float = -10.0,
        enable_wind: bool = False,
        wind_power: float = 15.0,
        turbulence_power: float = 1.5,
        max_episode_steps: int | None = 1000,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        num_threads: int | None = None,
        copy: bool = True,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        if num_threads is None:
            num_threads = min(usable_cores(), int(num_envs))
        self._core: VectorLander | None = VectorLander(
            int(num_envs),
            {
                AutoresetMode.NEXT_STEP: "NextStep",
                AutoresetMode.SAME_STEP: "SameStep",
                AutoresetMode.DISABLED: "Disabled",
            }[self.autoreset_mode],
            int(num_threads),
            render_mode,
            {
                "continuous": continuous,
                "gravity": gravity,
                "enable_wind": enable_wind,
                "wind_power": wind_power,
                "turbulence_power": turbulence_power,
                "max_episode_steps": max_episode_steps,
            },
        )
        warn_config(self._core._config_warnings())
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.continuous = continuous
        self.copy = copy
        self.metadata = {
            "autoreset_mode": self.autoreset_mode,
            "render_modes": ["rgb_array"],
            "render_fps": FPS,
        }
        self.single_observation_space = observation_space()
        self.single_action_space = action_space(continuous)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._buffers = self._new_buffers()

    @property
    def num_threads(self) -> int:
        """Threads a step runs on."""
        return self._open().num_threads

    def _open(self) -> VectorLander:
        if self._core is None:
            raise ClosedEnvironmentError("this vector environment was closed: make a new one")
        return self._core

    def _new_obs(self) -> np.ndarray:
        return np.empty((self.num_envs, 8), dtype=np.float32)

    def _new_buffers(self) -> tuple[np.ndarray, ...]:
        n = self.num_envs
        return (
            np.empty((n, 8), dtype=np.float32),
            np.empty(n, dtype=np.float64),
            np.empty(n, dtype=np.bool_),
            np.empty(n, dtype=np.bool_),
            np.empty(n, dtype=np.bool_),
            np.empty((n, 8), dtype=np.float32),
        )

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every copy (or those ``options["reset_mask"]`` selects);
        ``seed`` is an int (copy ``i`` gets ``seed + i``) or one per copy."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(
                    "If seeds are passed as a list the length must match "
                    f"num_envs={self.num_envs} but got length={len(seeds)}."
                )
        mask = None
        if options is not None and "reset_mask" in options:
            mask = options["reset_mask"]
            if not isinstance(mask, np.ndarray):
                raise TypeError(f"`options['reset_mask']` must be a numpy array, got {type(mask)}")
            if mask.shape != (self.num_envs,):
                raise ValueError(
                    f"`options['reset_mask']` must have shape `({self.num_envs},)`, got {mask.shape}"
                )
            if mask.dtype != np.bool_:
                raise TypeError(f"`options['reset_mask']` must have `dtype=np.bool_`, got {mask.dtype}")
            if not np.any(mask):
                raise ValueError(
                    "`options['reset_mask']` must contain a boolean array with at least one "
                    f"True value, got reset_mask={mask}"
                )
            mask = np.ascontiguousarray(mask)
        obs = self._new_obs() if self.copy else self._buffers[0]
        self._open().reset_into(seeds, mask, obs)
        return obs, {}

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every copy; returns batched ``(obs, rewards, terminations,
        truncations, infos)`` as gymnasium's vector envs do."""
        if self.continuous:
            actions = np.ascontiguousarray(actions, dtype=np.float64)
        else:
            actions = np.asarray(actions)
            if actions.dtype.kind not in "iub":
                raise InvalidAction(
                    f"discrete actions must be integers, got an array of {actions.dtype}"
                )
            actions = np.ascontiguousarray(actions, dtype=np.int64)
        buffers = self._new_buffers() if self.copy else self._buffers
        obs, rewards, terminated, truncated, ended, final_obs = buffers
        self._open().step_into(actions, *buffers)
        infos: dict[str, Any] = {}
        if self.autoreset_mode == AutoresetMode.SAME_STEP and ended.any():
            # The layout gymnasium's SyncVectorEnv gives for same-step resets.
            final = np.full(self.num_envs, fill_value=None, dtype=object)
            for i in np.flatnonzero(ended):
                final[i] = final_obs[i].copy()
            infos = {
                "final_obs": final,
                "_final_obs": ended.copy(),
                "final_info": {},
                "_final_info": ended.copy(),
            }
        return obs, rewards, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """Every copy's frame, (400, 600, 3) uint8 each, in ``rgb_array`` mode."""
        frames = self._open().render()
        return None if frames is None else tuple(frames)

    def close_extras(self, **kwargs: Any) -> None:
        """Stops the worker threads."""
        self._core = None

    def __repr__(self) -> str:
        threads = "closed" if self._core is None else f"num_threads={self._core.num_threads}"
        return f"LunarLanderVectorEnv(num_envs={self.num_envs}, {threads})"
