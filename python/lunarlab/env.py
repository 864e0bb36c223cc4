"""`LunarLanderEnv`: gymnasium's ``LunarLander-v3`` with lunarlab's Rust physics."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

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


class Vec2(NamedTuple):
    """A read-only ``(x, y)``, standing in for Box2D's ``b2Vec2``: ``.x``,
    ``.y`` and indexing work, and the floats are Box2D's float32 values."""

    x: float
    y: float


class BodyView:
    """A live, read-only view of one of the lander's Box2D bodies: the
    attributes of gymnasium's ``b2Body`` people read, always the current
    step's values (a view kept across ``reset`` shows the new episode)."""

    __slots__ = ("_env", "_index")

    def __init__(self, env: LunarLanderEnv, index: int) -> None:
        self._env = env
        self._index = index

    def _body(self) -> tuple[tuple[float, float], float, tuple[float, float], float]:
        body: tuple[tuple[float, float], float, tuple[float, float], float]
        body = self._env._state("lander")["bodies"][self._index]
        return body

    @property
    def position(self) -> Vec2:
        """The body's centre, as ``b2Body.position``."""
        return Vec2(*self._body()[0])

    @property
    def angle(self) -> float:
        """Rotation in radians, as ``b2Body.angle``."""
        return self._body()[1]

    @property
    def linearVelocity(self) -> Vec2:  # noqa: N802 (Box2D's name)
        """As ``b2Body.linearVelocity``."""
        return Vec2(*self._body()[2])

    @property
    def angularVelocity(self) -> float:  # noqa: N802 (Box2D's name)
        """As ``b2Body.angularVelocity``."""
        return self._body()[3]

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        raise AttributeError(
            f"lunarlab's lander bodies are read-only views, not Box2D bodies: no {name!r}; "
            "they have position, angle, linearVelocity and angularVelocity "
            "(legs also ground_contact)"
        )


class LegView(BodyView):
    """A leg's :class:`BodyView`, with gymnasium's ``ground_contact`` flag."""

    __slots__ = ()

    @property
    def ground_contact(self) -> bool:
        """The leg touches the ground (gymnasium's ``leg.ground_contact``)."""
        contact: bool = self._env._state("legs")["ground_contact"][self._index - 1]
        return contact


# Gymnasium attributes that hold Box2D objects or rendering state, and what
# lunarlab offers instead.
_NOT_PROVIDED = {
    "world": "lander, legs, game_over",
    "moon": "terrain_x / terrain_y, helipad_x1 / helipad_x2 / helipad_y",
    "sky_polys": "terrain_x / terrain_y",
    "particles": "render() (exhaust particles exist only for drawing)",
    "drawlist": "lander, legs",
    "screen": "render()",
    "clock": "render()",
}
_STATE = {
    "wind_idx",
    "torque_idx",
    "game_over",
    "prev_shaping",
    "helipad_x1",
    "helipad_x2",
    "helipad_y",
    "terrain_x",
    "terrain_y",
    "legs",
}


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

    def _state(self, name: str) -> dict[str, Any]:
        state = self._public_state()
        if state is None:
            raise AttributeError(
                f"{name!r} is not set before the first reset(), as in gymnasium"
            )
        return state

    @property
    def lander(self) -> BodyView | None:
        """The hull (gymnasium's ``lander`` body) as a read-only
        :class:`BodyView`; ``None`` before the first reset, as in gymnasium."""
        return None if self._public_state() is None else BodyView(self, 0)

    @property
    def legs(self) -> tuple[LegView, LegView]:
        """The left and right legs as read-only :class:`LegView` s."""
        self._state("legs")
        return (LegView(self, 1), LegView(self, 2))

    @property
    def wind_idx(self) -> int:
        """Gymnasium's wind index (an int; numpy int64 there). Drawn at
        reset and advanced every step no leg touches the ground; absent
        (``AttributeError``) without wind, as in gymnasium."""
        state = self._state("wind_idx")
        if "wind_idx" not in state:
            raise AttributeError("wind_idx")
        wind_idx: int = state["wind_idx"]
        return wind_idx

    @property
    def torque_idx(self) -> int:
        """Gymnasium's turbulence index; see :attr:`wind_idx`."""
        state = self._state("torque_idx")
        if "torque_idx" not in state:
            raise AttributeError("torque_idx")
        torque_idx: int = state["torque_idx"]
        return torque_idx

    @property
    def game_over(self) -> bool:
        """The hull touched the ground this episode (sticky until reset)."""
        game_over: bool = self._state("game_over")["game_over"]
        return game_over

    @property
    def prev_shaping(self) -> float | None:
        """The last step's shaping term (set by the step reset performs)."""
        prev: float | None = self._state("prev_shaping")["prev_shaping"]
        return prev

    @property
    def helipad_x1(self) -> float:
        """Left end of the helipad: ``chunk_x[CHUNKS // 2 - 1]``."""
        x1: float = self._state("helipad_x1")["helipad_x1"]
        return x1

    @property
    def helipad_x2(self) -> float:
        """Right end of the helipad: ``chunk_x[CHUNKS // 2 + 1]``."""
        x2: float = self._state("helipad_x2")["helipad_x2"]
        return x2

    @property
    def helipad_y(self) -> float:
        """``H / 4``, the height the observation measures from (the ground
        under the pad is at ``0.99 * H / 4``)."""
        y: float = self._state("helipad_y")["helipad_y"]
        return y

    @property
    def terrain_x(self) -> tuple[float, ...]:
        """x of the 11 terrain points: gymnasium's local ``chunk_x`` in
        ``reset`` (the ends of the moon's edges and of ``sky_polys``)."""
        xs: tuple[float, ...] = self._state("terrain_x")["terrain_x"]
        return xs

    @property
    def terrain_y(self) -> tuple[float, ...]:
        """Heights of the 11 terrain points: gymnasium's local ``smooth_y``
        (``sky_polys[i][0] == (terrain_x[i], terrain_y[i])``)."""
        ys: tuple[float, ...] = self._state("terrain_y")["terrain_y"]
        return ys

    def __getattr__(self, name: str) -> Any:
        # Reached when normal lookup fails, including when a property above
        # raised AttributeError: give the reason.
        if name in _NOT_PROVIDED:
            raise AttributeError(
                f"lunarlab's LunarLander has no Box2D {name!r}: the physics runs in Rust; "
                f"use env.unwrapped.{_NOT_PROVIDED[name]} instead"
            )
        if name in _STATE:
            if self._public_state() is None:
                raise AttributeError(
                    f"{type(self).__name__!r} has no {name!r} before the first reset(), "
                    "as in gymnasium"
                )
            if name in ("wind_idx", "torque_idx"):
                raise AttributeError(
                    f"{name!r} exists only with enable_wind=True, as in gymnasium"
                )
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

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
