"""The `topgrasp` Typer app and what its commands share: exit codes, one-line errors,
the common options, the Report that prints for users and turns errors into exit codes, and
the checks, before anything runs, that the outputs can be written (a usage error naming the
option, so that a wrong path costs no wait).

cli/ is the only place that prints for users and chooses exit codes. Heavy modules (Open3D,
shapely, the pipeline) are imported inside the commands so that `topgrasp --help` is fast.
"""

from __future__ import annotations

import os
import signal
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import get_args

import typer
from typer.core import TyperGroup

from topgrasp.presets import names as preset_names  # light: for --preset's help

try:  # Typer 0.29 carries its own copy of Click, whose exceptions its commands raise
    from typer._click import exceptions as click_errors
except ImportError:  # older Typer: Click itself
    from click import exceptions as click_errors

# Exit codes (README, "Exit codes"); 2, a usage or config error, is ConfigError.exit_code.
EXIT_OK = 0  # every input processed, every scene got at least one grasp
EXIT_FAILED = 1  # an input could not be read or processed, or an output not written
EXIT_USAGE = 2  # a bad command line, config or output path: refused before anything ran
EXIT_NO_GRASP = 3  # every input processed, but some scene got no grasp (its status says why)
EXIT_BELOW_BAR = 4  # eval: a --fail-under bar was not met
# Stopped by a signal: 128 + its number, as a shell reports a process the signal killed
# (SIGHUP 129, SIGINT 130, SIGTERM 143); no temporary file is left, no output half-replaced.
STOP_SIGNALS = (signal.SIGHUP, signal.SIGINT, signal.SIGTERM)
# The README's table; tests/corpus holds a case for each code.
EXIT_CODES = {
    EXIT_OK: "every input processed, and every scene got at least one grasp",
    EXIT_FAILED: "an input could not be read or processed, or an output not written",
    EXIT_USAGE: "usage or configuration error, or an output that cannot be written: nothing ran",
    EXIT_NO_GRASP: "every input processed, but some scene got no grasp",
    EXIT_BELOW_BAR: "eval: a --fail-under bar was not met",
    **{128 + sig: f"stopped by {sig.name}" for sig in STOP_SIGNALS},
}
PROG = "topgrasp"


class LearnGroup(TyperGroup):
    """`topgrasp learn`, whose commands are made only when one of them, or the group's help,
    is asked for: their flags come from topgrasp.learn.settings, which no other command
    needs to start."""

    def get_command(self, ctx, cmd_name):
        self._load()
        return super().get_command(ctx, cmd_name)

    def list_commands(self, ctx):
        self._load()
        return super().list_commands(ctx)

    def _load(self) -> None:
        if not self.commands:
            import cli.learn  # noqa: F401 - registers the commands on learn_app

            self.commands.update(typer.main.get_command(learn_app).commands)


class OneLineErrors(TyperGroup):
    """The `topgrasp` group, whose usage errors are one line on stderr (Typer draws a box of
    five lines, the usage and a hint around the message); --help is left as it is."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        args = list(sys.argv[1:] if args is None else args)
        try:
            code = super().main(args, prog_name, complete_var, False, **extra)
        except click_errors.NoArgsIsHelpError as e:  # the help is printed already
            code = e.exit_code
        except click_errors.UsageError as e:
            typer.echo(f"{PROG}: {usage_line(e, self.command_path(args), args)}", err=True)
            code = e.exit_code
        except click_errors.ClickException as e:
            typer.echo(f"{PROG}: {' '.join(e.format_message().split())}", err=True)
            code = e.exit_code
        except typer.Abort:
            typer.echo(f"{PROG}: aborted", err=True)
            code = EXIT_FAILED
        sys.exit(code if isinstance(code, int) else EXIT_OK)

    def command_path(self, args: list[str]) -> list[str]:
        """The command words `args` start with (['topgrasp', 'learn', 'cv']): Click's own
        context of an error is sometimes the top group's, or none."""
        path, group = [PROG], self
        for arg in args:
            command = group.get_command(None, arg) if isinstance(group, TyperGroup) else None
            if command is None:
                break
            path.append(arg)
            group = command
        return path


def usage_line(error: click_errors.UsageError, command: list[str], args: list[str]) -> str:
    """A usage error as one line: Click's message, where to look (the help of `command`),
    and for an option of `args` that looks like a file name (`detect -dash.ply`) how to
    pass it."""
    message = " ".join(error.message.split()).rstrip(".")
    if isinstance(error, click_errors.BadParameter):
        message = " ".join(error.format_message().split()).rstrip(".")  # names the option
        message = message.replace(": Value error, ", ": ")  # Typer's wording of a choice
    hint = f"see '{' '.join(command)} --help'"
    if isinstance(error, click_errors.NoSuchOption):
        possible = getattr(error, "possibilities", None)
        if possible:
            message += f"; did you mean {' or '.join(possible)}?"
        named = [a for a in args if a.startswith(error.option_name) and len(a) > 2]
        if named and not error.option_name.startswith("--"):
            hint = (
                f"a file name that starts with '-' goes after '--': "
                f"{' '.join(command)} -- {named[0]}"
            )
    return f"{message[:1].lower()}{message[1:]} ({hint})"


app = typer.Typer(
    # Help in Click's plain layout, for every command: Typer's rich boxes import rich and
    # markdown-it, 80 of the 90 ms a `--help` took (issue 13: within 4x a bare interpreter).
    rich_markup_mode=None,
    add_completion=True,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    cls=OneLineErrors,
    help="Two-finger grasps on the top surfaces of objects standing on a table.",
)
stages_app = typer.Typer(no_args_is_help=True, help="The pipeline's stages.")
config_app = typer.Typer(no_args_is_help=True, help="Pipeline configurations.")
learn_app = typer.Typer(
    rich_markup_mode=None,  # its commands are made late (LearnGroup), outside the app's
    no_args_is_help=True,
    cls=LearnGroup,
    help="Learn the closing direction from local geometry (the second seed document).",
)
app.add_typer(stages_app, name="stages")
app.add_typer(config_app, name="config")
app.add_typer(learn_app, name="learn")


def choices(kind) -> str:
    """The metavar of a choice: spaced, so that a narrow help column wraps between the
    choices (Typer's own, 'a|b|c', is cut inside a word)."""
    return " | ".join(get_args(kind))


ConfigOpt = typer.Option(
    None,
    "--config",
    "-c",
    help="YAML config (default: built-in defaults, as in the preset 'default').",
)
PresetOpt = typer.Option(
    None,
    "--preset",
    metavar=" | ".join(preset_names()),
    help="A config shipped with topgrasp, by name (instead of -c; "
    "'topgrasp config presets' lists them).",
)
SetOpt = typer.Option(
    None,
    "--set",
    metavar="<stage.key=value>",
    help="Override one option: stage.key=value (repeatable).",
)
DebugOpt = typer.Option(False, "--debug", help="Show the full traceback of an error.")


QuietOpt = typer.Option(
    False,
    "--quiet",
    "-q",
    help="Print only errors (on stderr) and what "
    "the command is run to print (config show's YAML, -o -): no tables, "
    "summaries or 'wrote' lines. The exit code still says how it went.",
)
VerboseOpt = typer.Option(
    False,
    "--verbose",
    "-v",
    help="Print more: each stage's time (detect, stage) and each scan's (eval).",
)


class Report:
    """What a command prints besides its data: errors as one line on stderr (with --debug
    re-raised instead), notices unless --quiet, details with --verbose. Notices go to
    stdout, or to stderr when stdout carries the data (`detect -o -`). `flags`: what the
    user typed for each library setting an error names (TopgraspError.named)."""

    def __init__(
        self,
        debug: bool,
        quiet: bool = False,
        verbose: bool = False,
        flags: dict[str, str] | None = None,
    ):
        self.debug, self.quiet, self.verbose = debug, quiet, verbose
        # a library setting -> the flag that sets it, for messages
        self.flags = {"preset": "--preset", "overrides": "--set", **(flags or {})}
        self.to_stderr = False
        self.aliases: dict[str, str] = {}  # a path in messages -> what the user gave ('-')
        if quiet and verbose:
            from topgrasp.errors import ConfigError

            raise typer.Exit(self.fail(ConfigError("--quiet and --verbose: give one of them")))

    def fail(self, error: Exception, where: Path | None = None) -> int:
        """Print `error`; its exit code. `where`: the input it happened on, named in the
        line of an internal error (a TopgraspError names its file itself)."""
        from topgrasp.errors import TopgraspError

        stop = stop_behind(error)
        if stop is not None:  # run() reports it
            raise stop
        if self.debug:
            raise error
        if isinstance(error, TopgraspError):
            message, code = str(error.named(self.flags)), error.exit_code
        else:  # a bug, not the user's fault: still one line, and say how to see more
            message = (
                f"{'' if where is None else f'{where}: '}internal error: "
                f"{type(error).__name__}: {error} (run with --debug)"
            )
            code = EXIT_FAILED
        for path, shown in self.aliases.items():
            message = message.replace(path, shown)
        typer.echo(f"{PROG}: " + " ".join(message.split()), err=True)
        return code

    def console(self):
        """A rich Console for tables and notices (stdout, or stderr: see the class)."""
        from rich.console import Console

        return Console(stderr=self.to_stderr, highlight=False)

    def note(self, text: str) -> None:
        """A notice ('wrote x'): not with --quiet."""
        if not self.quiet:
            typer.echo(text, err=self.to_stderr)

    def detail(self, text: str) -> None:
        """More detail: only with --verbose."""
        if self.verbose:
            typer.echo(text, err=self.to_stderr)

    @contextmanager
    def guard(self):
        """Any error inside ends the command: one line (see `fail`) and its exit code."""
        try:
            yield
        except Exception as e:  # noqa: BLE001 - every error becomes one line and an exit code
            raise typer.Exit(self.fail(e)) from None


def resolve_config(config: Path | None, preset: str | None, overrides: list[str] | None):
    """The config of -c or --preset (or the defaults), with --set's overrides."""
    from topgrasp.config import resolve
    from topgrasp.errors import ConfigError
    from topgrasp.presets import preset_path

    if config is not None and preset is not None:
        raise ConfigError(f"--config {config} and --preset {preset}: give one of them")
    if config is not None and not config.exists() and config.stem in preset_names():
        # the README's `-c configs/NAME.yaml` run outside the checkout: the preset installed
        raise ConfigError(
            f"{config}: no such config file (the preset shipped with topgrasp: "
            f"--preset {config.stem})"
        )
    return resolve(config if preset is None else preset_path(preset), overrides or [])


@app.callback(invoke_without_command=True)
def _main(version: bool = typer.Option(False, "--version", help="Print the version and exit.")):
    if version:
        from topgrasp import __version__

        typer.echo(f"topgrasp {__version__}")
        raise typer.Exit(EXIT_OK)


def check_outputs(
    targets: list[Path], inputs: list[Path], write_cfg=None, option: str = "--output"
) -> list[Path]:
    """A usage error, before anything runs, for an output that could not be written (its
    directory is read-only or could not be made; it is a directory, a FIFO, a device, read-only: see
    io/atomic.py's output_problem) or would replace an input or another output. With
    `write_cfg`, each target is a grasps JSON and the files written beside it count too.
    `option` is what the messages call the output. Returns every file to be written."""
    from topgrasp.errors import ConfigError
    from topgrasp.io.atomic import output_problem

    # realpath, not Path.resolve: that raises on a symlink loop, which output_problem names
    sources = {os.path.realpath(p) for p in inputs}
    written = []
    for target in targets:
        paths = [target]
        if write_cfg is not None:
            from topgrasp.stages.write import output_paths as written_by

            paths = written_by(target, write_cfg)
        if len(set(paths)) < len(paths):
            raise ConfigError(
                f"{option} {target}: the report (.md) or the graspnet array "
                f"(.graspnet.npy) would replace it; give the grasps file another "
                f"name (e.g. .json)"
            )
        for path in paths:
            if not Path(path).parent.exists():  # made when written: can it be?
                check_folder(Path(path).parent, "it would hold the output", option)
                continue
            problem = output_problem(path)
            if problem is not None:
                raise ConfigError(f"{option} {path}: {problem}")
            if os.path.realpath(path) in sources:
                raise ConfigError(
                    f"{option} {path}: is an input file; writing there would destroy it"
                )
        written += paths
    return written


def check_folder(folder: Path, writes: str, option: str = "--output") -> None:
    """A usage error, before anything runs, for an output folder that could not be made or
    written to (it is a file, or what would hold it is not a writable directory). `writes`
    says what the command puts there, `option` what the messages call it."""
    from topgrasp.errors import ConfigError

    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"{option} {folder}: is a file; {writes}")
    parent = next(p for p in [folder, *folder.absolute().parents] if p.exists())
    if not parent.is_dir():
        raise ConfigError(f"{option} {folder}: '{parent}' is a file, not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {folder}: '{parent}' is not writable")


class Stopped(BaseException):
    """A stop signal arrived: unwinds like KeyboardInterrupt, through every cleanup (the
    temporary files of atomic_output), past the commands' `except Exception`."""

    def __init__(self, number: int):
        super().__init__(number)
        self.number = number


def stop_behind(error: BaseException) -> BaseException | None:
    """The stop signal behind `error`, if one caused it. A signal arriving while a C
    extension initializes comes back wrapped: pybind11 (open3d) turns it into
    "ImportError: initialization failed", raised from the Stopped."""
    while error is not None:
        if isinstance(error, (Stopped, KeyboardInterrupt)):
            return error
        error = error.__cause__ or error.__context__
    return None
