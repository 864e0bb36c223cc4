"""Progress of training and reproductions from Python: a tqdm bar per seed
when tqdm is installed and someone watches (a terminal, or a notebook, where
``tqdm.auto`` draws widgets), plain lines on stderr otherwise (a log, CI),
as the command line prints them off a terminal."""

from __future__ import annotations

import sys
import time
from typing import Any

#: Off tqdm, how often a seed's line is printed (the command line's rate).
SEED_LINE_EVERY = 10.0
#: How often a reproduction's overall line is printed.
OVERALL_LINE_EVERY = 30.0


def _interactive() -> bool:
    """Whether stderr is a terminal or this runs in a Jupyter kernel."""
    return sys.stderr.isatty() or "ipykernel" in sys.modules


def _tqdm() -> Any:
    if not _interactive():
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm


def _message(line: dict[str, Any]) -> str:
    validation = "" if line["validation"] is None else f", validation {line['validation']:.1f}"
    return (
        f"{line['env_steps']} steps, mean100 {line['mean_100']:.1f}, "
        f"eps {line['epsilon']:.3f}{validation}"
    )


class Display:
    """Shows the lines ``lunarlab._lunarlab.train_run`` hands over."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self.tqdm = _tqdm() if enabled else None
        self.bars: dict[str, Any] = {}
        self.printed: dict[str, float] = {}
        self.done: set[str] = set()

    def show(self, lines: list[dict[str, Any]]) -> None:
        for line in lines:
            if "note" in line:
                self._print(f"{line['label']}: {line['note']}")
            elif "label" in line:
                self._seed(line)

    def _seed(self, line: dict[str, Any]) -> None:
        label = line["label"]
        if label in self.done:
            return
        position = line["env_steps"] if line["unit"] == "steps" else line["episode"]
        if self.tqdm is not None:
            bar = self.bars.get(label)
            if bar is None:
                bar = self.tqdm(total=line["total"], desc=label, unit="step" if line["unit"] == "steps" else "ep", leave=True)
                self.bars[label] = bar
            bar.n = position
            bar.set_postfix_str(_message(line), refresh=False)
            bar.refresh()
            if line["finished"] is not None:
                bar.set_postfix_str(line["finished"], refresh=False)
                bar.close()
                self.done.add(label)
            return
        if line["finished"] is not None:
            self._print(f"{label}: {line['finished']}")
            self.done.add(label)
            return
        now = time.monotonic()
        if now - self.printed.get(label, now - SEED_LINE_EVERY) >= SEED_LINE_EVERY:
            self._print(f"{label}: episode {line['episode']}: {_message(line)}")
            self.printed[label] = now

    def _print(self, text: str) -> None:
        if self.tqdm is not None:
            self.tqdm.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()


class ReproduceDisplay(Display):
    """A reproduction's progress: its overall line now and then, and each
    stage as it ends (dozens of seeds train; a bar each would be noise)."""

    def __init__(self, enabled: bool = True) -> None:
        super().__init__(enabled)
        self.tqdm = None
        self.overall_printed = float("-inf")

    def show(self, lines: list[dict[str, Any]]) -> None:
        for line in lines:
            if "note" in line:
                self._print(f"{line['label']}: {line['note']}")
            elif "overall" in line and time.monotonic() - self.overall_printed >= OVERALL_LINE_EVERY:
                self._print(line["overall"])
                self.overall_printed = time.monotonic()
