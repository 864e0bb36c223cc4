"""Re-runs a benchmark script inside its own virtualenv, creating it first."""

import os
import subprocess
import sys
from pathlib import Path


def reexec_in(venv: Path, requirements: Path, what: str) -> None:
    """Returns if this interpreter is `venv`'s; otherwise creates `venv` (pip
    installing `requirements`) if it does not exist and re-executes the
    running script there with the same arguments."""
    python = venv / "bin" / "python"
    if Path(sys.prefix).resolve() == venv.resolve():
        return
    if not python.exists():
        print(f"creating {venv} and installing {what} from PyPI (large download)", file=sys.stderr)
        subprocess.check_call([sys.executable, "-m", "venv", str(venv)])
        subprocess.check_call([str(python), "-m", "pip", "install", "-q", "-r", str(requirements)])
    os.execv(str(python), [str(python), *sys.argv])
