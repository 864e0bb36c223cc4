"""Demonstrations from any teacher, in lunarlab's episode file (JSON Lines:
a header naming the env, then one episode a line; docs/training.md)::

    import lunarlab

    seeds = lunarlab.training_seeds(0, 20)             # run seed 0's first 20 episodes
    lunarlab.record_demos(my_policy, seeds=seeds, out="demos.jsonl")
    lunarlab.train("dqn-guided", seeds=0, demos="demos.jsonl")

A Minari dataset (HDF5) is converted to that file by :func:`convert_minari`,
with h5py; ``lunarlab.train(demos=...)`` converts one itself (into a file
named by the dataset's digest), and ``record_demos(..., minari_id=...)``
writes one too, with minari. lunarlab's Rust side (``[guide] demos``) reads
only its own format.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lunarlab import _lunarlab
from lunarlab.env import LunarLanderEnv
from lunarlab.errors import InvalidDemos, MissingDependency
from lunarlab.runs import PathLike

#: The header's ``format`` and ``version``.
FORMAT, VERSION = "lunarlab-demos", 1
#: The env keys of a header, with gymnasium's defaults.
ENV_DEFAULTS: dict[str, Any] = {
    "continuous": False, "gravity": -10.0, "enable_wind": False, "wind_power": 15.0,
    "turbulence_power": 1.5, "max_episode_steps": 1000,
}


def training_seeds(run_seed: int, episodes: int) -> list[int]:
    """The reset seeds of run seed ``run_seed``'s first ``episodes``
    training episodes: episodes recorded with them stand exactly where the
    landing controller's demonstrations would."""
    return list(_lunarlab.training_seeds(run_seed, episodes))


def _env_header(env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    env = dict(ENV_DEFAULTS)
    for key, value in (env_kwargs or {}).items():
        if key not in ENV_DEFAULTS:
            raise InvalidDemos(f"env_kwargs[{key!r}]: unknown; allowed: {', '.join(ENV_DEFAULTS)}")
        env[key] = value
    return env


def _write(
    out: PathLike, env: Mapping[str, Any], source: str, episodes: Iterable[Mapping[str, Any]],
    before_replace: Callable[[], None] | None = None,
) -> Path:
    """Writes the episode file ``out`` atomically (a temporary file, then
    renamed); ``before_replace``, if given, runs between the two, and if it
    raises, the temporary file is removed and ``out`` left as it was."""
    path = Path(os.fspath(out))
    header = {"format": FORMAT, "version": VERSION, "env": dict(env), "source": source}
    lines = [json.dumps(header)] + [json.dumps(e) for e in episodes]
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    try:
        if before_replace is not None:
            before_replace()
    except BaseException:
        tmp.unlink()
        raise
    os.replace(tmp, path)
    return path


def _fly(act: Any, env: LunarLanderEnv, seed: int, limit: int, continuous: bool) -> dict[str, Any]:
    from lunarlab.scoring import _checked

    obs, _ = env.reset(seed=seed)
    observations, actions, rewards = [obs], [], []
    terminated = truncated = False
    while not (terminated or truncated):
        action = _checked(np.asarray(act(obs[None])), 1, continuous)[0]
        obs, reward, terminated, truncated, _ = env.step(action)
        truncated = truncated or len(actions) + 1 >= limit
        observations.append(obs)
        actions.append([float(a) for a in action] if continuous else int(action))
        rewards.append(float(reward))
    return {
        "seed": int(seed), "actions": actions,
        "observations": [[float(x) for x in o] for o in observations],
        "rewards": rewards, "terminated": bool(terminated), "truncated": bool(truncated),
    }


def record_demos(
    policy: Any,
    *,
    seeds: Iterable[int],
    out: PathLike,
    env_kwargs: Mapping[str, Any] | None = None,
    batched: bool | None = None,
    source: str = "",
    minari_id: str | None = None,
) -> Path:
    """Flies ``policy`` (SB3's ``predict``, or a callable, as
    :func:`lunarlab.evaluate` takes it) one episode per reset seed in
    ``seeds`` and writes them to ``out`` as lunarlab's episode file, with
    their seeds (so that training replays them through the env). The env
    is ``env_kwargs`` (gymnasium's defaults, ``max_episode_steps`` 1000).
    With ``minari_id`` (``"namespace/name-v0"``) the same episodes are also
    written as a local Minari dataset of ``lunarlab/LunarLander-v3`` (in
    ``MINARI_DATASETS_PATH``, or ``~/.minari/datasets``); that needs minari
    and h5py, and an id no local dataset has. Returns ``out``."""
    from lunarlab.scoring import _actor

    env_header = _env_header(env_kwargs)
    minari = None if minari_id is None else _minari_writer(minari_id)
    kwargs = {k: v for k, v in env_header.items() if k != "max_episode_steps"}
    continuous = bool(env_header["continuous"])
    act = _actor(policy, batched, continuous)
    env = LunarLanderEnv(**kwargs)
    try:
        episodes = [_fly(act, env, int(s), int(env_header["max_episode_steps"]), continuous) for s in seeds]
    finally:
        env.close()
    if not episodes:
        raise InvalidDemos("seeds = []: record at least one episode")
    source = source or type(policy).__name__

    def dataset() -> None:
        _write_minari(minari, str(minari_id), env_header, episodes, source)

    return _write(out, env_header, source, episodes, before_replace=None if minari is None else dataset)


def _minari_writer(dataset_id: str) -> Any:
    """minari, checked able to write a new local dataset ``dataset_id``."""
    try:
        import h5py  # type: ignore[import-not-found,import-untyped,unused-ignore]  # noqa: F401
        import minari  # type: ignore[import-not-found,import-untyped,unused-ignore]
    except ImportError as err:
        raise MissingDependency(f"minari_id={dataset_id!r} needs minari and h5py (pip install 'minari[hdf5]')") from err
    root = Path(os.environ.get("MINARI_DATASETS_PATH") or Path.home() / ".minari" / "datasets")
    if (root / dataset_id).exists():
        raise InvalidDemos(f"minari_id={dataset_id!r}: a local Minari dataset of that id exists ({root / dataset_id})")
    return minari


def _write_minari(minari: Any, dataset_id: str, env: Mapping[str, Any], episodes: list[dict[str, Any]], source: str) -> None:
    """``episodes`` as the local Minari dataset ``dataset_id`` of
    ``lunarlab/LunarLander-v3`` with ``env``'s settings."""
    import gymnasium
    from minari.data_collector import EpisodeBuffer  # type: ignore[import-not-found,import-untyped,unused-ignore]

    kwargs = {k: v for k, v in env.items() if k != "max_episode_steps"}
    gym_env = gymnasium.make("lunarlab/LunarLander-v3", max_episode_steps=int(env["max_episode_steps"]), **kwargs)
    dtype = np.float64 if env["continuous"] else np.int64
    buffers = []
    for i, e in enumerate(episodes):
        n = len(e["actions"])
        last = np.arange(n) == n - 1
        buffers.append(EpisodeBuffer(
            id=i, seed=e["seed"],
            observations=np.asarray(e["observations"], dtype=np.float32),
            actions=np.asarray(e["actions"], dtype=dtype),
            rewards=list(e["rewards"]),
            terminations=list(last & e["terminated"]), truncations=list(last & e["truncated"]),
        ))
    try:
        minari.create_dataset_from_buffers(
            dataset_id, buffers, env=gym_env, eval_env=gym_env, algorithm_name=source, data_format="hdf5",
        )
    finally:
        gym_env.close()


def _minari_file(dataset: PathLike) -> tuple[Path, Path | None]:
    """A Minari dataset's ``main_data.hdf5`` and ``metadata.json``, from the
    dataset's folder, its ``data`` folder or the HDF5 file itself."""
    path = Path(os.fspath(dataset))
    for data in (path / "data" / "main_data.hdf5", path / "main_data.hdf5", path):
        if data.is_file():
            metadata = data.parent / "metadata.json"
            return data, metadata if metadata.is_file() else None
    raise InvalidDemos(f"{path}: no Minari dataset (main_data.hdf5) there")


def _minari_env(metadata: Path | None, env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    """The env of a Minari dataset: its metadata's env_spec (refused unless
    it is a Lunar Lander), overridden by ``env_kwargs``."""
    kwargs: dict[str, Any] = {}
    if metadata is not None:
        spec = json.loads(metadata.read_text()).get("env_spec")
        if spec:
            spec = json.loads(spec) if isinstance(spec, str) else spec
            env_id = str(spec.get("id", ""))
            if "LunarLander" not in env_id:
                raise InvalidDemos(f"{metadata}: a dataset of {env_id!r}, not of LunarLander")
            kwargs = {k: v for k, v in (spec.get("kwargs") or {}).items() if k in ENV_DEFAULTS}
            if spec.get("max_episode_steps"):
                kwargs["max_episode_steps"] = int(spec["max_episode_steps"])
            kwargs.setdefault("continuous", "Continuous" in env_id)
    kwargs.update(env_kwargs or {})
    return _env_header(kwargs)


def _minari_seed(group: Any) -> int | None:
    seed = group.attrs.get("seed")
    if seed is None or isinstance(seed, (str, bytes)):
        return None
    return int(seed)


def convert_minari(dataset: PathLike, out: PathLike, *, env_kwargs: Mapping[str, Any] | None = None) -> Path:
    """Converts a Minari dataset (its folder, or its ``main_data.hdf5``:
    groups ``episode_N`` holding ``observations``, ``actions``, ``rewards``,
    ``terminations``, ``truncations``, the reset ``seed`` in the group's
    attributes) to lunarlab's episode file ``out``, in episode order. The
    env is the metadata's ``env_spec`` (a dataset of another env is
    refused), overridden by ``env_kwargs``. Needs h5py."""
    try:
        import h5py  # type: ignore[import-not-found,import-untyped,unused-ignore]
    except ImportError as err:
        raise MissingDependency("convert_minari needs h5py (pip install h5py)") from err
    data, metadata = _minari_file(dataset)
    env = _minari_env(metadata, env_kwargs)
    episodes = []
    with h5py.File(data, "r") as f:
        names = sorted((n for n in f if n.startswith("episode_")), key=lambda n: int(n.split("_")[1]))
        for name in names:
            g = f[name]
            actions = np.asarray(g["actions"])
            episodes.append({
                "seed": _minari_seed(g),
                "actions": actions.astype(float).tolist() if env["continuous"] else actions.astype(int).tolist(),
                "observations": np.asarray(g["observations"], dtype=np.float32).astype(float).tolist(),
                "rewards": np.asarray(g["rewards"], dtype=float).tolist(),
                "terminated": bool(np.asarray(g["terminations"])[-1]),
                "truncated": bool(np.asarray(g["truncations"])[-1]),
            })
    if not episodes:
        raise InvalidDemos(f"{data}: no episode_N groups")
    return _write(out, env, f"minari:{data}", episodes)


def is_minari_dataset(path: PathLike) -> bool:
    """Whether ``path`` is a Minari dataset (its folder, its ``data``
    folder or its ``main_data.hdf5``) rather than an episode file."""
    p = Path(os.path.expanduser(os.fspath(path)))
    return p.is_dir() or p.suffix in (".hdf5", ".h5")


def _digest(*paths: Path) -> str:
    h = hashlib.sha256()
    for path in paths:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    return h.hexdigest()[:32]


def demos_file(demos: PathLike) -> Path:
    """The episode file that training on ``demos`` reads: ``demos`` itself,
    or, for a Minari dataset, its conversion, kept in
    ``$XDG_DATA_HOME/lunarlab/minari/`` (default ``~/.local/share``) and
    named by the digest of the dataset's data and metadata. The run's
    configuration names that file: resuming reads it (its digest checked),
    and the same dataset gives the same file."""
    path = Path(os.path.expanduser(os.fspath(demos)))
    if not is_minari_dataset(path):
        return Path(os.path.abspath(path))
    data, metadata = _minari_file(path)
    digest = _digest(data, *([metadata] if metadata else []))
    home = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    store = Path(os.path.abspath(home)) / "lunarlab" / "minari"
    out = store / f"{digest}.jsonl"
    if not out.exists():
        store.mkdir(parents=True, exist_ok=True)
        convert_minari(path, out)
    return out
