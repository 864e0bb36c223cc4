"""Types of the Rust extension module (crates/lunarlab-py)."""

from os import PathLike
from typing import Any, Callable

import numpy as np

__version__: str

class Lander:
    def __new__(
        cls,
        render_mode: str | None = None,
        continuous: bool = False,
        gravity: float = -10.0,
        enable_wind: bool = False,
        wind_power: float = 15.0,
        turbulence_power: float = 1.5,
        max_episode_steps: int | None = None,
    ) -> Lander: ...
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]: ...
    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]: ...
    def render(self) -> np.ndarray | None: ...
    @property
    def render_mode(self) -> str | None: ...
    @property
    def continuous(self) -> bool: ...
    @property
    def gravity(self) -> float: ...
    @property
    def enable_wind(self) -> bool: ...
    @property
    def wind_power(self) -> float: ...
    @property
    def turbulence_power(self) -> float: ...
    _np_random_seed: int | None
    def _config_warnings(self) -> list[str]: ...
    def _rng_state(self) -> tuple[int, int, bool, int] | None: ...
    def _set_rng_state(self, state: int, inc: int, has_uint32: bool, uinteger: int) -> None: ...
    def _public_state(self) -> dict[str, Any] | None:
        """Gymnasium's public episode state, ``None`` before the first reset:
        ``wind_idx``/``torque_idx`` (with wind only), ``game_over``,
        ``prev_shaping``, ``helipad_x1/x2/y``, ``terrain_x``/``terrain_y``
        (11 floats each), ``bodies`` (hull, left leg, right leg as
        ``((x, y), angle, (vx, vy), omega)``) and ``ground_contact``."""

class VectorLander:
    def __new__(
        cls,
        num_envs: int,
        autoreset_mode: str,
        num_threads: int,
        render_mode: str | None,
        env: dict[str, Any],
    ) -> VectorLander: ...
    def reset_into(
        self, seeds: list[int | None], mask: np.ndarray | None, obs: np.ndarray
    ) -> None: ...
    def step_into(
        self,
        actions: np.ndarray,
        obs: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
        ended: np.ndarray,
        final_obs: np.ndarray,
    ) -> None: ...
    def render(self) -> list[np.ndarray] | None: ...
    @property
    def num_threads(self) -> int: ...
    def _config_warnings(self) -> list[str]: ...

class Policy:
    def __call__(self, obs: Any) -> Any: ...
    def q_values(self, obs: Any) -> np.ndarray: ...
    @property
    def algorithm(self) -> str: ...
    @property
    def heuristic(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def run_dir(self) -> str: ...
    @property
    def env_kwargs(self) -> dict[str, Any]: ...

def heuristic_action(obs: Any, continuous: bool = False) -> Any: ...
def load_policy(path: str | PathLike[str], seed: int | None = None) -> Policy:
    """The agent of a run folder (or its seed-N folder) as ``lunarlab eval``
    loads it. A finished seed's files are checked against the sizes and
    sha256 its result.json recorded: a damaged one raises ``ValueError``
    naming the file and both checksums."""

def training_seeds(run_seed: int, episodes: int) -> list[int]: ...
def create_run(
    *,
    preset: str | None,
    algo: str | None,
    heuristic: str | None,
    protocol: str,
    config_file: str | None,
    sets: list[str],
    seeds: str | list[int],
    out: str | None,
    force: bool,
    command: list[str],
    tensorboard: str | None = None,
) -> str:
    """Creates a run folder as ``lunarlab train`` does before training."""
def train_run(
    path: str,
    *,
    jobs: int | None,
    checkpoint_every: int,
    eval_episodes: int,
    wait: bool,
    on_progress: Callable[[list[dict[str, Any]]], None] | None,
) -> None:
    """Trains a run folder's unfinished seeds with the GIL released."""
def evaluate_run(path: str, *, episodes: int, seed_offset: int, epsilon: float) -> str:
    """Evaluates a run as ``lunarlab eval`` does; its eval.json as JSON."""
def run_info(path: str) -> str:
    """A run folder's manifest, configuration and results as JSON."""
def run_table(path: str, seed: int, table: str) -> str:
    """One seed's ``episodes`` or ``validation`` rows as JSON."""
def reproduce(
    *,
    preset: str,
    out: str,
    seeds: int | None,
    protocol: str | None,
    sweep: bool,
    jobs: int | None,
    force: bool,
    command: list[str],
    on_progress: Callable[[list[dict[str, Any]]], None] | None,
) -> str:
    """Reproduces the paper as ``lunarlab reproduce`` does; its files and
    stage times as JSON."""
def cli_main(argv: list[str], program: str | None = None) -> int:
    """Runs the ``lunarlab`` command line; its exit status."""
