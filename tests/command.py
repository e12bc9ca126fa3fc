"""Running the `topgrasp` command of this checkout as a real process (signals, exit codes,
memory and what reaches stderr can only be seen from outside).

`argv(setup)` runs what the console script runs (pyproject.toml: topgrasp = cli.main:run),
from this checkout whatever is installed, after `setup`: Python statements, e.g. a resource
limit or a monkeypatch that makes a failure happen at a chosen moment.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def argv(setup: str = "") -> list[str]:
    """The command line that starts `topgrasp` (arguments go after it)."""
    return [
        sys.executable,
        "-c",
        f"{setup}\nimport sys\nsys.argv[0] = 'topgrasp'\nfrom cli.main import run\nrun()",
    ]


def env(**extra: str) -> dict[str, str]:
    """The environment of such a process: this checkout first on the path, no inherited
    warning settings (they would replace the command's own), a wide terminal."""
    base = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    path = os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])
    return {**base, "PYTHONPATH": path, "COLUMNS": "200", **extra}


def run(setup: str, *args, timeout: float = 120, **extra_env: str) -> subprocess.CompletedProcess:
    """`topgrasp ARGS` as a process of its own after `setup`, waited for `timeout` seconds at
    most; its stdout and stderr as text."""
    return subprocess.run(
        [*argv(setup), *map(str, args)],
        env=env(**extra_env),
        capture_output=True,
        text=True,
        timeout=timeout,
    )
