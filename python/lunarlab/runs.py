"""Training, evaluating and reproducing from Python, and reading run folders.

These call the Rust library that ``lunarlab train``, ``lunarlab eval`` and
``lunarlab reproduce`` call, so a run folder made here is the one the command
line makes from the same arguments (apart from the command it records), and
either can resume or evaluate the other's::

    import lunarlab

    run = lunarlab.train("dqn", seeds=range(3), out="runs/dqn", protocol="lunarlab")
    run.validation()              # validation checks, a DataFrame with pandas
    lunarlab.evaluate(run, episodes=200)

Training runs with the GIL released. Ctrl-C stops every seed at the end of
its episode, writes its checkpoint and raises ``KeyboardInterrupt``;
``lunarlab.open_run(path).resume()`` then continues bit for bit.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Union

import numpy as np

from lunarlab import _lunarlab
from lunarlab._lunarlab import Policy, load_policy
from lunarlab._progress import Display, ReproduceDisplay
from lunarlab.errors import InvalidConfig

PathLike = Union[str, "os.PathLike[str]"]
Seeds = Union[int, str, Iterable[int]]

#: The paper's four metrics, in the order its tables give them.
METRICS = ("average_score", "probability_of_success", "average_fuel", "average_terminal_score")


@dataclass(frozen=True)
class Interval:
    """A metric across seeds: its mean and interquartile mean, each with a
    95% bootstrap interval, over ``n`` seeds."""

    mean: float
    low: float
    high: float
    iqm: float
    iqm_low: float
    iqm_high: float
    n: int

    @classmethod
    def _of(cls, across: Mapping[str, Any]) -> Interval:
        return cls(
            mean=across["mean"],
            low=across["mean_ci"][0],
            high=across["mean_ci"][1],
            iqm=across["iqm"],
            iqm_low=across["iqm_ci"][0],
            iqm_high=across["iqm_ci"][1],
            n=across["n"],
        )

    def __str__(self) -> str:
        return f"{self.mean:.2f} [{self.low:.2f}, {self.high:.2f}]"


@dataclass(frozen=True)
class Evaluation:
    """The paper's four metrics of every seed over the same held-out
    episodes, and across seeds with intervals (what ``lunarlab eval`` prints).

    ``per_seed`` has one row per seed: ``seed``, then each metric's mean and
    standard deviation over its episodes (``average_score``,
    ``average_score_std``, ...); a DataFrame with pandas, a numpy structured
    array without. ``metrics`` maps each metric to its :class:`Interval`.
    """

    per_seed: Any
    metrics: dict[str, Interval]
    episodes_per_seed: int
    first_seed: int | None
    epsilon: float | None

    @classmethod
    def _of(cls, report: Mapping[str, Any], per_seed: list[tuple[int, Mapping[str, Any]]]) -> Evaluation:
        rows = []
        for seed, metrics in per_seed:
            row: dict[str, Any] = {"seed": seed}
            for name in METRICS:
                row[name] = metrics[name]["mean"]
                row[f"{name}_std"] = metrics[name]["std"]
            rows.append(row)
        return cls(
            per_seed=table(rows),
            metrics={name: Interval._of(report[name]) for name in METRICS},
            episodes_per_seed=report.get("episodes_per_seed", report.get("eval_episodes_per_seed", 0)),
            first_seed=report.get("first_seed"),
            epsilon=report.get("epsilon"),
        )

    def __str__(self) -> str:
        lines = [f"{'metric':<24} {'mean':>9}  {'95% CI':<22} {'IQM':>9}"]
        for name, m in self.metrics.items():
            interval = f"[{m.low:.2f}, {m.high:.2f}]"
            lines.append(f"{name:<24} {m.mean:>9.2f}  {interval:<22} {m.iqm:>9.2f}")
        return "\n".join(lines)


class Run:
    """A run folder that ``lunarlab train`` or :func:`train` made.

    The folder is read when the object is made (and again by
    :meth:`resume`); its tables are read when asked for.
    """

    def __init__(self, path: PathLike) -> None:
        info = json.loads(_lunarlab.run_info(os.fspath(path)))
        manifest = info["manifest"]
        self.path = Path(info["path"])
        #: The algorithm, as ``lunarlab train --algo`` names it.
        self.algorithm: str = manifest["algo"]
        #: The heuristic mode (``off``, ``vanishing``, ``potential``, ``hurl``).
        self.heuristic: str = manifest["heuristic"]
        #: The training preset it started from, if any.
        self.preset: str | None = manifest["preset"]
        #: The training seeds.
        self.seeds: list[int] = manifest["seeds"]
        #: ``tabular`` or ``dqn``.
        self.family: str = info["family"]
        #: The whole configuration, as the folder's config.toml holds it.
        self.config_toml: str = info["config"]
        #: The manifest (run.toml): version, commit, command.
        self.manifest: dict[str, Any] = manifest
        #: Each finished seed's result.json.
        self.results: dict[int, dict[str, Any]] = {
            int(seed): result for seed, result in info["results"].items() if result is not None
        }

    @property
    def finished(self) -> bool:
        """Whether every seed has trained and been evaluated."""
        return len(self.results) == len(self.seeds)

    def evaluation(self) -> Evaluation:
        """The held-out evaluation every seed ended training with (the run's
        summary.json); raises ``ValueError`` until every seed has finished."""
        summary_path = self.path / "summary.json"
        if not self.finished or not summary_path.is_file():
            raise ValueError(
                f"{self.path} is not finished: seeds {self._unfinished()} have not trained; "
                "call resume() to finish them"
            )
        summary = json.loads(summary_path.read_text())
        return Evaluation._of(summary, [(r["seed"], r["evaluation"]["metrics"]) for r in summary["per_seed"]])

    def metrics(self) -> Any:
        """One row per finished seed: ``seed``, ``episodes`` and ``env_steps``
        trained, then the paper's four metrics over its held-out episodes."""
        rows = []
        for seed in sorted(self.results):
            result = self.results[seed]
            row: dict[str, Any] = {
                "seed": seed,
                "episodes": result["episodes"],
                "env_steps": result["env_steps"],
            }
            row.update({name: result["evaluation"]["metrics"][name]["mean"] for name in METRICS})
            rows.append(row)
        return table(rows)

    def episodes(self, seed: int | None = None) -> Any:
        """The training log, one row per episode (``score``, ``length``,
        ``fuel``, ``epsilon``, ``loss``...), of one seed or of every seed
        with a leading ``run_seed`` column."""
        return self._table("episodes", seed)

    def validation(self, seed: int | None = None) -> Any:
        """The validation checks (``episode``, ``env_steps``, ``score``,
        ``success``, ``played``, ``steps``), of one seed or of every seed with
        a leading ``run_seed`` column; empty for a run that does not validate."""
        return self._table("validation", seed)

    def policy(self, seed: int | None = None) -> Policy:
        """A seed's trained agent, as :func:`lunarlab.load_policy` loads it."""
        return load_policy(self.path, seed)

    def resume(
        self,
        *,
        jobs: int | None = None,
        checkpoint_every: int = 50,
        eval_episodes: int = 100,
        wait: bool = False,
        progress: bool = True,
    ) -> Run:
        """Trains the seeds that have not finished (as ``lunarlab train
        --resume``) and returns the run read again. ``wait``: wait for a seed
        another process is training instead of raising ``BlockingIOError``."""
        display = Display(enabled=progress)
        try:
            _lunarlab.train_run(
                os.fspath(self.path),
                jobs=_count("jobs", jobs),
                checkpoint_every=_count("checkpoint_every", checkpoint_every),
                eval_episodes=_count("eval_episodes", eval_episodes),
                wait=wait,
                on_progress=display.show if progress else None,
            )
        finally:
            display.close()
        return Run(self.path)

    def _unfinished(self) -> list[int]:
        return [seed for seed in self.seeds if seed not in self.results]

    def _table(self, name: str, seed: int | None) -> Any:
        if seed is not None:
            if seed not in self.seeds:
                raise InvalidConfig(f"{self.path} has no seed {seed}; its seeds are {self.seeds}")
            return table(json.loads(_lunarlab.run_table(os.fspath(self.path), seed, name)))
        rows = []
        for s in self.seeds:
            rows.extend({"run_seed": s, **row} for row in json.loads(_lunarlab.run_table(os.fspath(self.path), s, name)))
        return table(rows)

    def __repr__(self) -> str:
        return (
            f"<lunarlab.Run {self.algorithm} (heuristic {self.heuristic}) seeds {self.seeds} "
            f"at {self.path}, {len(self.results)}/{len(self.seeds)} finished>"
        )


def open_run(path: PathLike) -> Run:
    """The run folder at ``path`` (made by ``lunarlab train`` or :func:`train`).
    A missing one raises ``FileNotFoundError``."""
    return Run(path)


def train(
    preset: str | None = None,
    *,
    seeds: Seeds = 0,
    out: PathLike | None = None,
    protocol: str = "paper",
    config: Mapping[str, Any] | None = None,
    algo: str | None = None,
    heuristic: str | None = None,
    config_file: PathLike | None = None,
    jobs: int | None = None,
    force: bool = False,
    checkpoint_every: int = 50,
    eval_episodes: int = 100,
    wait: bool = False,
    progress: bool = True,
    tensorboard: PathLike | None = None,
    demos: PathLike | None = None,
) -> Run:
    """Trains ``preset`` (``lunarlab presets`` lists them) on ``seeds`` into
    the run folder ``out``, as ``lunarlab train`` does, and returns the run.

    ``seeds``: one seed, a list or range, or text as ``--seeds`` takes it
    (``"0..5"``). ``protocol``: ``paper`` (the paper's stop rule and final
    weights) or ``lunarlab`` (a fixed budget and the best-validated weights).
    ``config``: keys to override, as ``--set`` takes them, nested or dotted
    (``{"episodes": 300, "env": {"enable_wind": True}}`` or
    ``{"env.enable_wind": True}``). ``out``: default ``runs/<preset>``; an
    existing folder raises ``FileExistsError`` unless ``force`` replaces it.
    ``jobs``: seeds trained at once (default: one per core).
    ``tensorboard``: a folder for TensorBoard scalars too (``[log]
    tensorboard``), one run per seed in ``tensorboard/seed-N``.
    ``demos``: an episode file (lunarlab's format; ``record_demos`` and
    ``convert_minari`` write one) or a Minari dataset's folder (converted
    first, see :func:`lunarlab.demos.demos_file`), whose first
    ``guide.demo_episodes`` episodes are the demonstrations (``[guide]
    demos``, its absolute path); one lunarlab refuses raises
    :class:`lunarlab.InvalidDemos`.

    A bad preset, key, value or seed raises :class:`lunarlab.InvalidConfig`
    naming it, with nothing written. Progress shows as tqdm bars when tqdm is
    installed, as plain lines otherwise (``progress=False``: nothing).
    """
    arguments = {
        "preset": preset, "seeds": seeds, "out": out, "protocol": protocol, "config": config,
        "algo": algo, "heuristic": heuristic, "config_file": config_file, "jobs": jobs,
        "force": force, "checkpoint_every": checkpoint_every, "eval_episodes": eval_episodes,
        "tensorboard": tensorboard, "demos": demos,
    }
    defaults = {"seeds": 0, "protocol": "paper", "force": False, "checkpoint_every": 50, "eval_episodes": 100}
    shown = ", ".join(
        f"{key}={_shown(value)}" for key, value in arguments.items()
        if value is not None and defaults.get(key, None) != value
    )
    # Every argument is checked before the folder is made.
    jobs, checkpoint_every, eval_episodes = (
        _count("jobs", jobs),
        _count("checkpoint_every", checkpoint_every),
        _count("eval_episodes", eval_episodes),
    )
    if demos is not None:
        from lunarlab.demos import demos_file  # demos imports this module

        demos = demos_file(demos)
    path = _lunarlab.create_run(
        preset=preset,
        algo=algo,
        heuristic=heuristic,
        protocol=protocol,
        config_file=None if config_file is None else os.fspath(config_file),
        sets=settings(config or {}) + (
            [] if demos is None else [f"guide.demos={json.dumps(os.fspath(demos))}"]
        ),
        seeds=_seeds(seeds),
        out=None if out is None else os.fspath(out),
        force=force,
        command=[f"lunarlab.train({shown})"],
        tensorboard=None if tensorboard is None else os.fspath(tensorboard),
    )
    return Run(path).resume(
        jobs=jobs, checkpoint_every=checkpoint_every, eval_episodes=eval_episodes,
        wait=wait, progress=progress,
    )


def evaluate_run(
    run: Run | PathLike, *, episodes: int = 100, seed_offset: int = 0, epsilon: float = 0.0
) -> Evaluation:
    """Evaluates every seed of ``run`` on ``episodes`` held-out episodes,
    reset seeds 2^40 + ``seed_offset`` on, as ``lunarlab eval`` does (and,
    as it does, records the result in the run's eval.json). ``epsilon``:
    exploration while evaluated, for tabular agents (the paper's epsilon
    table); DQN agents act greedily."""
    path = run.path if isinstance(run, Run) else Path(os.fspath(run))
    report = json.loads(
        _lunarlab.evaluate_run(
            os.fspath(path),
            episodes=_count("episodes", episodes),
            seed_offset=_count("seed_offset", seed_offset, least=0),
            epsilon=_number("epsilon", epsilon),
        )
    )
    return Evaluation._of(report, [(s["seed"], s["metrics"]) for s in report["per_seed"]])


@dataclass(frozen=True)
class Report:
    """A reproduction: its folder, the files the report wrote (index.html,
    README.md, the tables' data) and each stage's time in seconds."""

    out: Path
    written: list[Path]
    times: dict[str, float]

    @property
    def index(self) -> Path:
        """The HTML report."""
        return self.out / "index.html"


def reproduce(
    preset: str = "quick",
    *,
    out: PathLike = "report",
    seeds: int | None = None,
    protocol: str | None = None,
    sweep: bool = False,
    jobs: int | None = None,
    force: bool = False,
    progress: bool = True,
) -> Report:
    """Reproduces every table and figure of the paper into ``out``, as
    ``lunarlab reproduce`` does: presets ``quick``, ``full``, ``sweep`` and
    ``tiny`` (``lunarlab presets`` lists them). Calling it again resumes after
    Ctrl-C and reuses finished seeds. ``seeds``: training seeds per
    experiment instead of the preset's; ``protocol``: ``paper`` or
    ``lunarlab`` only; ``sweep``: train lunarlab's heuristic sweep too."""
    arguments = {"preset": preset, "out": out, "seeds": seeds, "protocol": protocol,
                 "sweep": sweep or None, "jobs": jobs, "force": force or None}
    shown = ", ".join(f"{key}={_shown(value)}" for key, value in arguments.items() if value is not None)
    display = ReproduceDisplay(enabled=progress)
    try:
        outcome = json.loads(
            _lunarlab.reproduce(
                preset=preset,
                out=os.fspath(out),
                seeds=None if seeds is None else _count("seeds", seeds),
                protocol=protocol,
                sweep=sweep,
                jobs=_count("jobs", jobs),
                force=force,
                command=[f"lunarlab.reproduce({shown})"],
                on_progress=display.show if progress else None,
            )
        )
    finally:
        display.close()
    return Report(
        out=Path(os.fspath(out)),
        written=[Path(p) for p in outcome["written"]],
        times={t["stage"]: t["seconds"] for t in outcome["times"]},
    )


def settings(config: Mapping[str, Any], prefix: str = "") -> list[str]:
    """``config`` as ``key=value`` assignments, the values written as TOML,
    nested mappings as dotted keys. A value TOML cannot hold raises
    :class:`InvalidConfig` naming its key."""
    if not isinstance(config, Mapping):
        raise InvalidConfig(f"config must be a mapping of keys to values, got {type(config).__name__}")
    assignments = []
    for key, value in config.items():
        if not isinstance(key, str) or not key:
            raise InvalidConfig(f"config key {key!r}: keys are non-empty strings")
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping):
            assignments.extend(settings(value, f"{dotted}."))
        else:
            assignments.append(f"{dotted}={_toml(dotted, value)}")
    return assignments


def _toml(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(key, v) for v in value) + "]"
    raise InvalidConfig(
        f"config[{key!r}] = {value!r}: expected a bool, number, string, list or mapping"
    )


def _seeds(seeds: Seeds) -> str | list[int]:
    if isinstance(seeds, str):
        return seeds
    items = [seeds] if isinstance(seeds, (int, np.integer)) else seeds
    try:
        listed = list(items)  # type: ignore[arg-type]
    except TypeError:
        raise InvalidConfig(
            f"seeds = {seeds!r}: expected a seed, a list or range of seeds, or text like '0..5'"
        ) from None
    for seed in listed:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise InvalidConfig(f"seed {seed!r} is not an integer")
        if seed < 0 or seed >= 2**32:
            raise InvalidConfig(f"run seed {seed} is out of range: run seeds must be below 2^32")
    return [int(s) for s in listed]


def _count(name: str, value: int | None, least: int = 1) -> Any:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidConfig(f"{name} = {value!r} is not an integer")
    if value < least or value >= 2**64:
        raise InvalidConfig(f"{name} = {value} is out of range; allowed: at least {least}")
    return int(value)


def _number(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidConfig(f"{name} = {value!r} is not a number")
    return float(value)


def _shown(value: Any) -> str:
    if isinstance(value, range):
        return repr(list(value))
    if isinstance(value, os.PathLike):
        return repr(os.fspath(value))
    return repr(value)


def table(rows: list[dict[str, Any]]) -> Any:
    """Rows as a pandas DataFrame when pandas is installed, else as a numpy
    structured array (a column of ints with gaps becomes float with NaN)."""
    try:
        import pandas as pd
    except ImportError:
        return _structured(rows)
    return pd.DataFrame.from_records(rows)


def _structured(rows: list[dict[str, Any]]) -> np.ndarray:
    names: list[str] = []
    for row in rows:
        names.extend(key for key in row if key not in names)
    columns = []
    for name in names:
        values = [row.get(name) for row in rows]
        present = [v for v in values if v is not None]
        if present and all(isinstance(v, bool) for v in present) and len(present) == len(values):
            columns.append(np.array(values, dtype=bool))
        elif present and all(isinstance(v, int) and not isinstance(v, bool) for v in present) and len(present) == len(values):
            columns.append(np.array(values, dtype=np.int64))
        elif all(isinstance(v, (int, float)) for v in present):
            columns.append(np.array([np.nan if v is None else v for v in values], dtype=np.float64))
        else:
            columns.append(np.array(["" if v is None else str(v) for v in values], dtype=object))
    dtype = [(name, column.dtype) for name, column in zip(names, columns)]
    out = np.empty(len(rows), dtype=dtype)
    for name, column in zip(names, columns):
        out[name] = column
    return out
