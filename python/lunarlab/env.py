"""`LunarLanderEnv`: gymnasium's ``LunarLander-v3`` with lunarlab's Rust physics."""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from lunarlab._lunarlab import Lander

FPS = 50
VIEWPORT_W = 600
VIEWPORT_H = 400


def observation_space() -> spaces.Box:
    """Gymnasium v3's observation bounds (observations are not clipped to them)."""
    low = np.array([-2.5, -2.5, -10.0, -10.0, -2 * math.pi, -10.0, -0.0, -0.0]).astype(np.float32)
    high = np.array([2.5, 2.5, 10.0, 10.0, 2 * math.pi, 10.0, 1.0, 1.0]).astype(np.float32)
    return spaces.Box(low, high)


def action_space(continuous: bool) -> spaces.Space[Any]:
    """``Discrete(4)``, or two float32 throttles in [-1, 1]."""
    if continuous:
        return spaces.Box(-1, +1, (2,), dtype=np.float32)
    return spaces.Discrete(4)


def warn_config(warnings: list[str]) -> None:
    """Gymnasium's warnings for wind or turbulence outside the recommended range."""
    for message in warnings:
        gymnasium.logger.warn(message)


class LunarLanderEnv(Lander, gymnasium.Env[np.ndarray, Any]):
    """Gymnasium's ``LunarLander`` (v3), stepped in Rust.

    The same constructor arguments, spaces, ``reset``/``step`` results and
    random stream as ``gymnasium.envs.box2d.LunarLander``: for the same seed
    and actions the observations are bit-identical until the first ground
    contact. ``reset`` and ``step`` are the Rust methods themselves.
    ``gymnasium.make("lunarlab/LunarLander-v3")`` adds gymnasium's usual
    wrappers, the ``TimeLimit`` of 1000 steps among them.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": FPS}

    def __init__(
        self,
        render_mode: str | None = None,
        continuous: bool = False,
        gravity: float = -10.0,
        enable_wind: bool = False,
        wind_power: float = 15.0,
        turbulence_power: float = 1.5,
    ) -> None:
        # The Rust base class was built (and validated) from the same
        # arguments in __new__; only the Python attributes are set here.
        warn_config(self._config_warnings())
        self.observation_space = observation_space()
        self.action_space = action_space(continuous)

    @property
    def _np_random(self) -> np.random.Generator | None:  # type: ignore[override]
        """A numpy Generator in the environment's current random state (a
        snapshot: drawing from it does not advance the environment)."""
        state = self._rng_state()
        if state is None:
            return None
        generator = np.random.Generator(np.random.PCG64())
        generator.bit_generator.state = {
            "bit_generator": "PCG64",
            "state": {"state": state[0], "inc": state[1]},
            "has_uint32": int(state[2]),
            "uinteger": state[3],
        }
        return generator

    @_np_random.setter
    def _np_random(self, value: np.random.Generator | None) -> None:
        if value is None:
            raise ValueError("np_random cannot be unset")
        state = value.bit_generator.state
        if state.get("bit_generator") != "PCG64":
            raise ValueError(
                f"np_random must be a Generator on PCG64 (gymnasium's), got {state.get('bit_generator')}"
            )
        self._set_rng_state(
            state["state"]["state"],
            state["state"]["inc"],
            bool(state["has_uint32"]),
            state["uinteger"],
        )

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """The current frame, (400, 600, 3) uint8, in ``rgb_array`` mode."""
        if self.render_mode is None:
            env_id = self.spec.id if self.spec is not None else "lunarlab/LunarLander-v3"
            gymnasium.logger.warn(
                "You are calling render method without specifying any render mode. "
                "You can specify the render_mode at initialization, "
                f'e.g. gym.make("{env_id}", render_mode="rgb_array")'
            )
            return None
        return Lander.render(self)

    def close(self) -> None:
        """Nothing to release: the world lives as long as the object."""

    def __reduce__(self) -> tuple[Any, ...]:
        # Like gymnasium's EzPickle: a pickle rebuilds the environment from
        # its constructor arguments (the episode in progress is not kept).
        return (
            type(self),
            (
                self.render_mode,
                self.continuous,
                self.gravity,
                self.enable_wind,
                self.wind_power,
                self.turbulence_power,
            ),
        )
