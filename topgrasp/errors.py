"""The errors topgrasp raises for users.

Every message says where (file, stage or key), what was expected and what came, so the CLI
can print it as one line. Each class carries the exit code the CLI uses for it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping


class TopgraspError(Exception):
    """Base class; `exit_code` is what the command line exits with.

    An error about the caller's own settings (a function's parameters, a settings field) is
    made from `naming`, which writes the message given how to call each setting: the library
    says the settings' own names ("workers 0: at least 1"), a front end its own (`named`: the
    CLI says "--workers 0: at least 1", the flag the user typed).
    """

    exit_code = 1

    def __init__(
        self, message: str = "", *, naming: Callable[[Callable[[str], str]], str] | None = None
    ):
        super().__init__(message if naming is None else naming(str))
        self.naming = naming

    def named(self, names: Mapping[str, str]) -> TopgraspError:
        """This error with each setting it names called as `names` says (the others keep
        their names); itself when it was not made from `naming`."""
        if self.naming is None:
            return self
        naming = self.naming
        return type(self)(naming=lambda name: naming(lambda key: names.get(key, name(key))))

    def __reduce__(self):  # `naming` is a function, which pickle cannot carry to a process
        return (type(self), (str(self),)) if self.naming is not None else super().__reduce__()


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
