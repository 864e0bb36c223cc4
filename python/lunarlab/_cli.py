"""The ``lunarlab`` command that ``pip install .`` puts on PATH: the Rust
command line itself (``lunarlab_cli::main_with``), run inside the extension
module, so a Python user trains, evaluates and reproduces without cargo."""

from __future__ import annotations

import os
import shutil
import sys

from lunarlab._lunarlab import cli_main


def main() -> None:
    """Runs ``lunarlab`` with this process's arguments and exits with its status."""
    # Slurm tasks run the command again: this console script, not Python.
    program = shutil.which("lunarlab") if sys.argv[0].endswith("__main__.py") else sys.argv[0]
    argv = ["lunarlab", *sys.argv[1:]]
    sys.exit(cli_main(argv, os.path.abspath(program) if program else None))


if __name__ == "__main__":
    main()
