"""The errors topgrasp raises for users.

Every message says where (file, stage or key), what was expected and what came, so the CLI
can print it as one line. Each class carries the exit code the CLI uses for it.
"""

from __future__ import annotations


class TopgraspError(Exception):
    """Base class; `exit_code` is what the command line exits with."""

    exit_code = 1


class ConfigError(TopgraspError):
    """A bad configuration file, key, stage name or value (a usage error)."""

    exit_code = 2


class InputError(TopgraspError):
    """An input file that is missing, unreadable, truncated or holds no usable points."""

    exit_code = 1


class OutputError(TopgraspError):
    """An output that could not be written: the disk is full, the target is read-only or
    not a regular file (a FIFO, a device), its directory is missing. Found before the work
    starts, the CLI reports it as a usage error (exit 2) instead."""

    exit_code = 1


class StageError(TopgraspError):
    """A stage could not run on what it was given (e.g. missing earlier results)."""

    exit_code = 1

    def __init__(self, stage: str, message: str):
        super().__init__(f"stage '{stage}': {message}")
        self.stage = stage
