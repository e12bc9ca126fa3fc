"""The `topgrasp` command (the console script `cli.main:run`): the app of cli/app.py with
every command registered, and how a process runs it (warnings, stop signals).

One module per command group: detect, eval, sim, stages (stage, stages), view, synth, config,
learn; cli/app.py holds what they share.
"""

from __future__ import annotations

import os
import signal
import sys
import warnings

import typer

import cli.config  # noqa: F401

# registering their commands on `app`, in the order --help lists them (learn's: see
# cli.app.LearnGroup)
import cli.detect  # noqa: F401
import cli.eval  # noqa: F401
import cli.sim  # noqa: F401
import cli.stages  # noqa: F401
import cli.synth  # noqa: F401
import cli.view  # noqa: F401
from cli.app import PROG, STOP_SIGNALS, Stopped, app

__all__ = ["app", "run"]


def _stop(number: int, _frame) -> None:
    for sig in STOP_SIGNALS:  # once: a second signal must not cut the cleanup short
        signal.signal(sig, signal.SIG_IGN)
    raise Stopped(number)


def quiet_warnings() -> None:
    """No Python warning reaches a user's stderr. Numeric ones (overflow, invalid value, as
    RuntimeWarning) become errors: a result computed through them is not written, and the
    line names the scan (the fix belongs in the computation). The others (deprecations in
    the libraries we use) are for developers, whose tests turn every warning into an error
    (pyproject.toml). PYTHONWARNINGS or -W, when given, decide instead. The filters go into
    PYTHONWARNINGS too, for eval's worker processes: spawned, they inherit no filters."""
    if sys.warnoptions or "PYTHONWARNINGS" in os.environ:
        return
    os.environ["PYTHONWARNINGS"] = "ignore,error::RuntimeWarning"  # last one wins
    warnings.simplefilter("ignore")
    warnings.simplefilter("error", RuntimeWarning)


def run() -> None:
    """Console-script entry point."""
    quiet_warnings()
    for sig in STOP_SIGNALS:
        if signal.getsignal(sig) is not signal.SIG_IGN:  # nohup, a background job: as asked
            signal.signal(sig, _stop)
    try:
        app(prog_name=PROG)
    except (Stopped, KeyboardInterrupt) as e:
        number = e.number if isinstance(e, Stopped) else signal.SIGINT
        typer.echo(
            f"{PROG}: {'interrupted' if number == signal.SIGINT else 'stopped'} "
            f"({signal.Signals(number).name})",
            err=True,
        )
        sys.exit(128 + number)
