"""The `topgrasp` command: thin wrappers over library calls.

This is the only place that prints for users and chooses exit codes. Heavy modules (Open3D,
shapely, the pipeline) are imported inside the commands so that `topgrasp --help` is fast.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import warnings
from pathlib import Path
from typing import List, Literal, Optional, get_args

import typer
from typer.core import TyperArgument, TyperCommand, TyperGroup

from topgrasp.presets import presets as shipped_presets  # light: for --preset's help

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
    EXIT_USAGE: "usage or configuration error, or an output that cannot be written: "
                "nothing ran",
    EXIT_NO_GRASP: "every input processed, but some scene got no grasp",
    EXIT_BELOW_BAR: "eval: a --fail-under bar was not met",
    **{128 + sig: f"stopped by {sig.name}" for sig in STOP_SIGNALS},
}
PROG = "topgrasp"


class FlagsWithoutMetavar:
    """Help without a `<bool>` after each flag (--quiet takes no value; Typer's help shows
    one anyway): the metavar of every flag, --help's included, is blanked. An argument
    taking several paths shows `<path>`, not Python's `<list[Path]>` (the `...` after its
    name says "several")."""

    def get_params(self, ctx):
        params = super().get_params(ctx)
        for param in params:
            if getattr(param, "is_flag", False) and not param.metavar:
                param.metavar = ""
            elif isinstance(param, TyperArgument) and param.type_descriptor.is_list:
                (element,) = get_args(param.type_descriptor.annotation)
                shown = "<path>" if element is Path else f"<{element.__name__}>"
                param.display_type_rich = lambda ctx, shown=shown: shown
        return params


class Command(FlagsWithoutMetavar, TyperCommand):
    """Every topgrasp command (see FlagsWithoutMetavar)."""


class Group(FlagsWithoutMetavar, TyperGroup):
    """The command groups (stages, config, learn)."""


class OneLineErrors(FlagsWithoutMetavar, TyperGroup):
    """The `topgrasp` group, whose usage errors are one line on stderr (Typer draws a box of
    five lines, the usage and a hint around the message); --help is left as it is."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True,
             **extra):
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

    def command_path(self, args: List[str]) -> List[str]:
        """The command words `args` start with (['topgrasp', 'learn', 'cv']): Click's own
        context of an error is sometimes the top group's, or none."""
        path, group = [PROG], self
        for arg in args:
            command = getattr(group, "commands", {}).get(arg)
            if command is None:
                break
            path.append(arg)
            group = command
        return path


def usage_line(error: click_errors.UsageError, command: List[str], args: List[str]) -> str:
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
            hint = (f"a file name that starts with '-' goes after '--': "
                    f"{' '.join(command)} -- {named[0]}")
    return f"{message[:1].lower()}{message[1:]} ({hint})"


app = typer.Typer(add_completion=True, no_args_is_help=True, pretty_exceptions_enable=False,
                  cls=OneLineErrors,
                  help="Two-finger grasps on the top surfaces of objects standing on a table.")
stages_app = typer.Typer(no_args_is_help=True, cls=Group, help="The pipeline's stages.")
config_app = typer.Typer(no_args_is_help=True, cls=Group, help="Pipeline configurations.")
learn_app = typer.Typer(no_args_is_help=True, cls=Group, help="Learn the closing direction from local "
                                                   "geometry (the second seed document).")
app.add_typer(stages_app, name="stages")
app.add_typer(config_app, name="config")
app.add_typer(learn_app, name="learn")

# The fixed choices, as types, so that --help lists them and Click refuses others (exit 2).
# Written out (importing them would load numpy for every --help); tests/test_cli_ux.py
# keeps them equal to the library's own lists, which check its Python callers.
Formats = Literal["json", "graspnet"]
Executors = Literal["process", "dask"]  # eval/runner.py EXECUTORS
Suites = Literal["samples", "failure-modes"]
Features = Literal["planar", "ellipsoid", "ellipsoid-unit"]  # learn/experiment.py FEATURES
Models = Literal["lr", "lwr"]
Weights = Literal["gaussian", "boundary", "geometry"]  # learn/crossval.py WEIGHTS
Orientations = Literal["none", "oracle", "label-free", "sign-free"]  # ...ORIENTATIONS


def choices(kind) -> str:
    """The metavar of a choice: spaced, so that a narrow help column wraps between the
    choices (Typer's own, 'a|b|c', is cut inside a word)."""
    from typing import get_args

    return " | ".join(get_args(kind))

ConfigOpt = typer.Option(None, "--config", "-c", help="YAML config (default: built-in defaults, "
                                                        "as in the preset 'default').")
PresetOpt = typer.Option(None, "--preset", metavar=" | ".join(shipped_presets()), help="A config shipped with topgrasp, by name "
                         "(instead of -c; 'topgrasp config presets' lists them).")
SetOpt = typer.Option(None, "--set", metavar="<stage.key=value>", help="Override one option: stage.key=value (repeatable).")
DebugOpt = typer.Option(False, "--debug", help="Show the full traceback of an error.")


QuietOpt = typer.Option(False, "--quiet", "-q", help="Print only errors (on stderr) and what "
                        "the command is run to print (config show's YAML, -o -): no tables, "
                        "summaries or 'wrote' lines. The exit code still says how it went.")
VerboseOpt = typer.Option(False, "--verbose", "-v", help="Print more: each stage's time "
                          "(detect, stage) and each scan's (eval).")


class Report:
    """What a command prints besides its data: errors as one line on stderr (with --debug
    re-raised instead), notices unless --quiet, details with --verbose. Notices go to
    stdout, or to stderr when stdout carries the data (`detect -o -`)."""

    def __init__(self, debug: bool, quiet: bool = False, verbose: bool = False):
        self.debug, self.quiet, self.verbose = debug, quiet, verbose
        self.to_stderr = False
        self.aliases: dict[str, str] = {}  # a path in messages -> what the user gave ('-')
        if quiet and verbose:
            from topgrasp.errors import ConfigError

            raise typer.Exit(self.fail(ConfigError("--quiet and --verbose: give one of them")))

    def fail(self, error: Exception, where: Optional[Path] = None) -> int:
        """Print `error`; its exit code. `where`: the input it happened on, named in the
        line of an internal error (a TopgraspError names its file itself)."""
        from topgrasp.errors import TopgraspError

        stop = stop_behind(error)
        if stop is not None:  # run() reports it
            raise stop
        if self.debug:
            raise error
        if isinstance(error, TopgraspError):
            message, code = str(error), error.exit_code
        else:  # a bug, not the user's fault: still one line, and say how to see more
            message = (f"{'' if where is None else f'{where}: '}internal error: "
                       f"{type(error).__name__}: {error} (run with --debug)")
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


def _config(config: Optional[Path], preset: Optional[str], overrides: Optional[List[str]]):
    from topgrasp.config import resolve
    from topgrasp.errors import ConfigError
    from topgrasp.presets import preset_path, presets

    if config is not None and preset is not None:
        raise ConfigError(f"--config {config} and --preset {preset}: give one of them")
    if config is not None and not config.exists() and config.stem in presets():
        # the README's `-c configs/NAME.yaml` run outside the checkout: the preset installed
        raise ConfigError(f"{config}: no such config file (the preset shipped with topgrasp: "
                          f"--preset {config.stem})")
    return resolve(config if preset is None else preset_path(preset), overrides or [])


@app.callback(invoke_without_command=True)
def _main(version: bool = typer.Option(False, "--version", help="Print the version and exit.")):
    if version:
        from topgrasp import __version__

        typer.echo(f"topgrasp {__version__}")
        raise typer.Exit(EXIT_OK)


@app.command(cls=Command)
def detect(
    scenes: List[Path] = typer.Argument(..., help="PLY or PCD files; '-' "
                                        "reads one from stdin (PLY or PCD, by its header)."),
    output: Optional[str] = typer.Option(
        None, "--output", "-o", metavar="<path>", help="With one scene: the grasps JSON file "
        "(default <scene>.grasps.json here), or a directory if it ends with '/'; '-' writes "
        "the JSON to stdout and nothing else there (no report or array; the default for a "
        "scene from stdin). With several: a directory (default: here). Missing folders are "
        "made."),
    config: Optional[Path] = ConfigOpt,
    preset: Optional[str] = PresetOpt,
    set_: Optional[List[str]] = SetOpt,
    format: Formats = typer.Option("json", "--format", metavar=choices(Formats), help="'json', or 'graspnet': also "
                                   "write graspnetAPI's grasp array beside the JSON "
                                   "(scene.grasps.graspnet.npy)."),
    orientation_model: Optional[Path] = typer.Option(
        None, "--orientation-model", help="A model from 'topgrasp learn train': each grasp "
        "also gets the closing direction it predicts."),
    viz: Optional[Path] = typer.Option(
        None, "--viz", help="With one scene: also draw it, as a .png (the sensor's view and a "
        "top-down view) or an interactive 3-D .html."),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Find and score grasps in each scene; write grasps JSON and a Markdown report each.

    Each scene's table goes to stdout (to stderr with -o -, which leaves stdout to the JSON).
    A scene without a grasp says why and exits 3; with --quiet, only the exit code does.
    """
    import tempfile

    from topgrasp.io.stream import STDIN

    report = Report(debug, quiet, verbose)
    to_stdout = output == STDIN or (output is None and [str(s) for s in scenes] == [STDIN])
    report.to_stderr = to_stdout
    try:
        from topgrasp.errors import ConfigError

        if STDIN in map(str, scenes) and len(scenes) > 1:
            raise ConfigError(f"{STDIN}: stdin holds one scene; detect it alone")
        if to_stdout and (len(scenes) > 1 or format == "graspnet"):
            raise ConfigError(f"--output {STDIN}: stdout takes one scene's grasps JSON only"
                              + ("" if len(scenes) > 1 else " (no graspnet array)"))
        targets = [None] if to_stdout else output_paths(scenes, output)
        # Before the config, which imports every stage (a second): a wrong -o costs no wait.
        check_outputs([t for t in targets if t is not None], scenes)
        extra = ["write.graspnet=true"] if format == "graspnet" else []
        if orientation_model is not None:
            extra.append(f"orientation.model={json.dumps(str(orientation_model))}")
        cfg = _config(config, preset, (set_ or []) + extra)
        written = [] if to_stdout else check_outputs(targets, scenes, cfg["write"])
        if viz is not None:
            check_viz(viz, scenes, targets, cfg["write"])
            written.append(viz)
        from topgrasp.pipeline import check_config

        check_config(cfg)
    except Exception as e:  # noqa: BLE001 - every error becomes one line and an exit code
        raise typer.Exit(report.fail(e))
    from topgrasp.io.atomic import parent_folders
    from topgrasp.io.results import scene_document

    codes = []
    with tempfile.TemporaryDirectory(prefix="topgrasp-stdin-") as spool_dir, \
            parent_folders(written):
        for scene_path, target in zip(scenes, targets):
            try:
                if str(scene_path) == STDIN:
                    from topgrasp.io.stream import spool

                    scene_path = spool(sys.stdin.buffer, spool_dir)
                    report.aliases[str(scene_path)] = STDIN
                scene = detect_one(scene_path, cfg, target, report.aliases.get(str(scene_path)))
            except Exception as e:  # noqa: BLE001
                codes.append(report.fail(e, scene_path))
                continue
            doc = scene_document(scene, cfg.as_dict())
            if to_stdout:
                from topgrasp.stages.write import grasps_json

                sys.stdout.write(grasps_json(doc))
                sys.stdout.flush()
            if not quiet:
                shown = report.aliases.get(str(scene_path), scene_path)
                for warning in doc["warnings"]:  # one line each, as errors are, but exit 0
                    typer.echo(f"topgrasp: warning: {shown}: {warning}", err=True)
                print_scene(doc, target, report.console())
            if verbose:
                report.detail("  ".join(f"{t['stage']} {t['seconds'] * 1000:.0f} ms"
                                        for t in doc["timings"]))
            if viz is not None:
                try:
                    from topgrasp.io.clouds import read_cloud
                    from topgrasp.viz import write_picture

                    write_picture(viz, doc, read_cloud(scene_path).cloud)
                except Exception as e:  # noqa: BLE001
                    codes.append(report.fail(e, scene_path))
                    continue
                report.note(f"wrote {viz}")
            got_grasp = any(obj["grasps"] for obj in doc["objects"])
            codes.append(EXIT_OK if got_grasp else EXIT_NO_GRASP)
    raise typer.Exit(EXIT_FAILED if EXIT_FAILED in codes else max(codes, default=EXIT_OK))


def detect_one(path: Path, cfg, target: Optional[Path], shown: Optional[str]):
    """The pipeline on the scan at `path`, written to `target` (None: not written); `shown`,
    when given, is what the results call the input (`-` for a scan spooled from stdin)."""
    from dataclasses import replace

    from topgrasp.pipeline import PIPELINE, Context, detect as run_detect, run_stages
    from topgrasp.io.scene_file import raw_scene

    if shown is None:
        return run_detect(path, cfg, target)
    scene = run_stages(raw_scene(path), PIPELINE, Context(cfg, None))
    scene = replace(scene, source=replace(scene.source, path=shown))
    return scene if target is None else run_stages(scene, ["write"], Context(cfg, target))


def output_paths(scenes: List[Path], output: Optional[str]) -> List[Path]:
    """Where each scene's grasps JSON goes; a usage error when two would collide.

    `output` names a folder when it is one, ends with '/', or there are several scenes (a
    missing folder is made, as for every output); otherwise the one scene's grasps file."""
    from topgrasp.errors import ConfigError

    is_folder = output is not None and (Path(output).is_dir() or output.endswith(("/", os.sep))
                                        or len(scenes) > 1)
    if output is not None and not is_folder:
        return [Path(output)]
    folder = Path(output or ".")
    if len(scenes) > 1 and (folder.is_file() or folder.suffix.lower() == ".json"):
        raise ConfigError(f"--output {output}: with {len(scenes)} scenes, --output must be a "
                          f"directory (made if missing)")
    targets = [folder / f"{Path(s).stem}.grasps.json" for s in scenes]
    seen = {}
    for scene, target in zip(scenes, targets):
        if target in seen:
            raise ConfigError(f"{seen[target]} and {scene} would both write {target}; "
                              f"rename one or run them separately")
        seen[target] = scene
    return targets


def check_viz(viz: Path, scenes: List[Path], targets: List[Path], write_cfg) -> None:
    """A usage error, before anything runs, for a `detect --viz` picture that could not be
    drawn: several scenes, a suffix other than .png or .html, or an unwritable path."""
    from topgrasp.errors import ConfigError
    from topgrasp.stages.write import output_paths as written_by
    from topgrasp.viz import check_kind

    if len(scenes) != 1:
        raise ConfigError(f"--viz {viz}: draws one scene, got {len(scenes)}; run detect once "
                          f"per scene, or 'topgrasp view' on each grasps JSON")
    check_kind(viz, "--viz")
    check_outputs([viz], scenes, option="--viz")
    if viz.resolve() in {p.resolve() for p in written_by(targets[0], write_cfg)}:
        raise ConfigError(f"--viz {viz}: detect writes its grasps JSON or report there")


def check_outputs(targets: List[Path], inputs: List[Path], write_cfg=None,
                  option: str = "--output") -> List[Path]:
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
            raise ConfigError(f"{option} {target}: the report (.md) or the graspnet array "
                              f"(.graspnet.npy) would replace it; give the grasps file another "
                              f"name (e.g. .json)")
        for path in paths:
            if not Path(path).parent.exists():  # made when written: can it be?
                check_folder(Path(path).parent, "it would hold the output", option)
                continue
            problem = output_problem(path)
            if problem is not None:
                raise ConfigError(f"{option} {path}: {problem}")
            if os.path.realpath(path) in sources:
                raise ConfigError(f"{option} {path}: is an input file; writing there would "
                                  f"destroy it")
        written += paths
    return written


# Column heads that fit a terminal; the JSON and the Markdown report use the full names.
# The seed method's metrics keep their prefix: the same grasps have msv/vew/gii of their own.
SHORT = {"force_closure": "fc", "friction_score": "min mu", "epsilon": "eps",
         "seed_msv": "seed msv", "seed_vew": "seed vew", "seed_gii": "seed gii",
         "principal_axis": "axis"}
YES_NO = ("force_closure",)  # 0/1 metrics: a yes or no, not a measure


def print_scene(doc, target: Optional[Path], console) -> None:
    """The scene's objects and grasps as a compact table (centres and poses are in the JSON).
    A terminal too narrow for every column loses the last ones, which a line names, rather
    than every value cut to '…'."""
    from rich import box
    from rich.measure import Measurement
    from rich.table import Table

    from topgrasp.io.report import fmt, has_learned, headline_metrics, summary_rows

    n = len(doc["objects"])
    # the title on a line of its own, never wrapped: a path cut in two cannot be copied
    console.print(f"{doc['input']['path']}: {n} object{'' if n == 1 else 's'}, "
                  f"{doc['total_seconds'] * 1000:.0f} ms, status {doc['status']}",
                  soft_wrap=True, highlight=False, markup=False)
    metrics = headline_metrics(doc)
    learned = ["learned"] if has_learned(doc) else []  # degrees from the geometric closing
    heads = ["obj", "points", "top m", "grasp", "width m", "score"] + [
        SHORT.get(m, m) for m in metrics] + learned
    rows, previous, notes = [], None, []
    for r in summary_rows(doc):
        same = r["object"] == previous  # later grasps of an object: only the grasp columns
        previous = r["object"]
        if r["status"] != "ok" and not same:  # said in full below: too long for a column
            notes.append(f"object {r['object']}: {r['status']}")
        values = r.get("metrics", {})
        rows.append([*(["", "", ""] if same else [str(r["object"]), str(r["points"]),
                                                  fmt(r["height"], 3)]),
                     SHORT.get(r.get("method"), fmt(r.get("method"))), fmt(r.get("width"), 3),
                     fmt(r.get("score"), 2),
                     *[metric_cell(m, values.get(m)) for m in metrics],
                     *[fmt(r.get("learned_deg"), 1) for _ in learned]])
    for shown in range(len(heads), 5, -1):  # the six first columns stay
        table = Table(box=box.SIMPLE_HEAD, pad_edge=False)
        for head in heads[:shown]:
            table.add_column(head, justify="right", no_wrap=True)
        for row in rows:
            table.add_row(*row[:shown])
        wide = console.options.update_width(10**4)  # measured uncut, not squeezed to fit
        if Measurement.get(console, wide, table).maximum <= console.width:
            break
    if n:  # no objects: the title says so, an empty table would say nothing more
        console.print(table)
        if shown < len(heads):
            notes.insert(0, f"({', '.join(heads[shown:])}: no room in this terminal; "
                            "the JSON has them)")
    for note in notes:
        console.print(note, highlight=False, markup=False)
    if target is not None:
        console.print(f"wrote {target}", style="dim", highlight=False, markup=False)


def metric_cell(name: str, value) -> str:
    from topgrasp.io.report import fmt

    if name in YES_NO and value is not None:
        return "yes" if value else "no"
    return fmt(value, 3)


@app.command("eval", cls=Command)
def eval_(
    dataset: Optional[Path] = typer.Argument(None, help="A folder of PLY/PCD scans (searched "
                                             "recursively); not with --compare."),
    output: Path = typer.Option(Path("eval"), "--output", "-o", help="Directory for "
                                "report.json, report.md and the PNG figures (created if "
                                "missing)."),
    compare: Optional[tuple[Path, Path]] = typer.Option(
        None, "--compare", metavar="A B", help="Instead of running: print what changed from "
        "report A to report B (two report.json files)."),
    config: Optional[Path] = ConfigOpt,
    preset: Optional[str] = PresetOpt,
    set_: Optional[List[str]] = SetOpt,
    workers: int = typer.Option(1, "--workers", help="Scans processed in parallel processes."),
    executor: Executors = typer.Option("process", "--executor", metavar=choices(Executors), help="'process' (local, --workers) "
                                 "or 'dask': run the scans on the cluster at --scheduler."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="<address>", help="The dask.distributed "
                                            "scheduler's address (tcp://host:8786)."),
    fail_under: Optional[List[str]] = typer.Option(
        None, "--fail-under", metavar="<metric=value>", help="Exit 4 when the overall score is below "
        "(repeatable; e.g. f_measure=0.8)."),
    noise_seeds: int = typer.Option(0, "--noise-seeds", metavar="K", help="Also run each "
                                    "scan on K copies with depth noise and report how far "
                                    "each object's top grasp moves (0: off)."),
    noise_sigma: float = typer.Option(0.001, "--noise-sigma", metavar="METRES", help="The "
                                      "noise of --noise-seeds: Gaussian, along each point's "
                                      "ray from the sensor."),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Run and score the pipeline over a folder of scans, or --compare two runs.

    Scans with a per-point `label` field are scored (segmentation, grasps); others are timed.
    With --noise-seeds K, each scan also runs on K noisy copies: how far its top grasps move.
    """
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TimeRemainingColumn

    report = Report(debug, quiet, verbose)
    if compare is not None or dataset is None:
        raise typer.Exit(compare_runs(dataset, compare, report))
    try:
        check_folder(output, "eval writes a folder of reports")  # before the imports
        from topgrasp.eval.figures import FIGURES, write_figures
        from topgrasp.eval.runner import (check_bars, check_executor, check_noise, markdown,
                                          parse_bars, run_eval)
        from topgrasp.eval.tables import stability_lines, summary_table
        from topgrasp.io.atomic import atomic_output, new_folder, output_set
        from topgrasp.pipeline import check_config

        if output.is_dir():
            check_outputs([output / name for name in ("report.json", "report.md", *FIGURES)],
                          [])
        cfg = _config(config, preset, set_)
        check_config(cfg)
        check_executor(workers, executor, scheduler)
        check_noise(noise_seeds, noise_sigma)
        bars = parse_bars(fail_under or [])
        # on stderr, and only on a terminal: stdout holds only the results, and a script's
        # log gets no bar (nor the blank line a stopped bar leaves)
        progress_console = Console(stderr=True)
        with Progress("[progress.description]{task.description}", BarColumn(),
                      "{task.completed}/{task.total}", TimeRemainingColumn(),
                      console=progress_console, transient=True,
                      disable=quiet or not progress_console.is_terminal) as bar:
            task = bar.add_task("scans", total=None)
            doc = run_eval(dataset, cfg, workers,
                           progress=lambda done, total: bar.update(task, completed=done,
                                                                   total=total),
                           executor=executor, scheduler=scheduler,
                           noise_seeds=noise_seeds, noise_sigma=noise_sigma)
        missed = check_bars(doc, bars)
        # made only now, so a failed run leaves nothing; the reports and figures of one
        # run are one set, replaced together
        with new_folder(output), output_set():
            with atomic_output(output / "report.json") as tmp:
                tmp.write_text(json.dumps(doc, indent=1) + "\n")
            figures = [path.name for path in write_figures(doc, output)]
            with atomic_output(output / "report.md") as tmp:
                tmp.write_text(markdown(doc, figures))
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    for row in doc["scans"]:
        if "seconds" in row:
            report.detail(f"{row['path']}: {row['seconds'] * 1000:.0f} ms")
    if not quiet:
        console = report.console()
        console.print(summary_table(doc))
        for renderable in stability_lines(doc):
            console.print(renderable)
    for failure in doc["failures"]:
        typer.echo(f"failed: {failure['path']}: {failure['error']}", err=True)
    report.note(f"wrote {output / 'report.json'}, " + ", ".join(["report.md", *figures]))
    for line in missed:
        typer.echo(f"topgrasp: below the bar: {line}", err=True)
    raise typer.Exit(EXIT_BELOW_BAR if missed else EXIT_FAILED if doc["failures"] else EXIT_OK)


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


def compare_runs(dataset: Optional[Path], reports: Optional[tuple[Path, Path]],
                 report: Report) -> int:
    """`eval --compare A B`: print what changed from run A to run B; the exit code."""
    from rich.console import Console

    try:
        from topgrasp.errors import ConfigError
        from topgrasp.eval.compare import compare
        from topgrasp.eval.tables import compare_tables
        from topgrasp.io.results import read_document

        if reports is None:
            raise ConfigError("eval needs a DATASET folder to run on, or --compare A B "
                              "(two report.json files)")
        if dataset is not None:
            raise ConfigError(f"eval: a DATASET ({dataset}) or --compare, not both")
        changes = compare(*(read_document(p, "eval_report") for p in reports))
    except Exception as e:  # noqa: BLE001
        return report.fail(e)
    console = Console(highlight=False)
    for renderable in compare_tables(changes, *map(str, reports)):
        console.print(renderable)
    return EXIT_OK


@app.command(cls=Command)
def stage(
    name: str = typer.Argument(..., help="The stage (see `topgrasp stages list`)."),
    input: Path = typer.Argument(..., help="A PLY/PCD scan, or what an earlier stage wrote."),
    output: Path = typer.Option(..., "--output", "-o", help="The stage file to write (for "
                                "'write': the grasps JSON)."),
    config: Optional[Path] = ConfigOpt,
    preset: Optional[str] = PresetOpt,
    set_: Optional[List[str]] = SetOpt,
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Run one stage alone; run them all in turn to get what `detect` gives.

    A scene that has already failed (its status says why) passes through unchanged, as in
    `detect`. Exit codes as for `detect`: `write` exits 3 when no object got a grasp.
    """
    report = Report(debug, quiet, verbose)
    try:
        check_outputs([output], [input])  # before the stages' imports
        from topgrasp.errors import ConfigError
        from topgrasp.registry import STAGES

        if name not in STAGES:
            raise ConfigError(f"unknown stage {name!r}; valid: " + ", ".join(STAGES))
        cfg = _config(config, preset, set_)
        written = check_outputs([output], [input], cfg["write"] if name == "write" else None)
        from topgrasp.io.atomic import parent_folders
        from topgrasp.io.scene_file import is_scene_file, load_scene, raw_scene, save_scene
        from topgrasp.pipeline import Context, check_config, run_stages

        check_config(cfg, [name])
        if is_scene_file(input):
            scene, names = load_scene(input), [name]
        else:  # a raw scan: it is loaded first
            scene, names = raw_scene(input), (["load"] if name == "load" else ["load", name])
        skipped = scene.status != "ok" and name != "write"
        with parent_folders(written):
            scene = run_stages(scene, names, Context(cfg, output if name == "write" else None))
            if name != "write":
                save_scene(output, scene, cfg.as_dict())
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    report.note(f"{name}: {'skipped, ' if skipped else ''}{scene.status}; wrote {output}")
    if not skipped:
        report.detail(f"{name} {scene.history[-1].seconds * 1000:.0f} ms")
    got_grasp = any(obj.grasps for obj in scene.objects or ())
    raise typer.Exit(EXIT_NO_GRASP if name == "write" and not got_grasp else EXIT_OK)


@app.command(cls=Command)
def view(
    result: Path = typer.Argument(..., help="A grasps JSON that 'topgrasp detect' wrote."),
    output: Optional[Path] = typer.Option(
        None, "--output", "-o", help="A .png (the sensor's view and a top-down view) or an "
        "interactive 3-D .html (default: RESULT with the suffix .png)."),
    cloud: Optional[Path] = typer.Option(
        None, "--cloud", help="The scan the grasps were found in (default: the JSON's "
        "input.path, as given or relative to the JSON's folder); its sha256 must match."),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Draw a scene from its grasps JSON and its scan."""
    report = Report(debug, quiet, verbose)
    try:
        from topgrasp.io.results import read_document
        from topgrasp.viz import check_kind, scene_cloud, write_picture

        target = result.with_suffix(".png") if output is None else output
        check_kind(target, "--output")
        check_outputs([target], [result] + ([] if cloud is None else [cloud]))
        from topgrasp.io.atomic import parent_folders

        doc = read_document(result)
        with parent_folders([target]):
            write_picture(target, doc, scene_cloud(doc, result, cloud))
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    report.note(f"wrote {target}")


@stages_app.command("list", cls=Command)
def stages_list(quiet: bool = QuietOpt, verbose: bool = VerboseOpt, debug: bool = DebugOpt):
    """The stages in pipeline order, one per line."""
    from topgrasp.registry import STAGES

    Report(debug, quiet, verbose)  # the list is the data: printed with --quiet too

    for name in STAGES:
        typer.echo(name)


@stages_app.command("show", cls=Command)
def stages_show(name: str = typer.Argument(..., help="A stage name, or 'gripper'."),
                quiet: bool = QuietOpt,
                verbose: bool = VerboseOpt,
                debug: bool = DebugOpt):
    """A stage's summary, inputs, outputs and options with defaults and meaning (or the
    gripper's, which the grasp and quality stages share)."""
    from rich.console import Console
    from rich.table import Table

    report = Report(debug, quiet, verbose)
    try:
        from topgrasp.config import describe
        from topgrasp.registry import STAGES

        options = describe(name)
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    console = Console()
    if name == "gripper":
        console.print("[bold]gripper[/bold]: the parallel-jaw gripper (metres) and its friction, "
                      "shared by the grasp and quality stages")
    else:
        info = STAGES[name]
        console.print(f"[bold]{name}[/bold]: {info.summary}")
        console.print(f"needs: {', '.join(sorted(info.requires)) or '-'};  "
                      f"gives: {', '.join(sorted(info.provides)) or '-'}")
        if info.doc:
            console.print(info.doc, markup=False, highlight=False)
    from topgrasp.options import yaml_value

    table = Table("option", "default", "allowed", "meaning")
    for column in table.columns:  # folded, never cut short with an ellipsis
        column.overflow = "fold"
    for option, allowed, default, doc in options:
        table.add_row(option, yaml_value(default), allowed, doc)
    console.print(table)


@config_app.command("validate", cls=Command)
def config_validate(file: Path = typer.Argument(..., help="A YAML config."),
                    quiet: bool = QuietOpt,
                    verbose: bool = VerboseOpt,
                    debug: bool = DebugOpt):
    """Check a config file: exit 0 when valid, 2 with the first problem otherwise."""
    report = Report(debug, quiet, verbose)
    try:
        from topgrasp.pipeline import check_config

        check_config(_config(file, None, []))  # and the files it names (the orientation model)
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    report.note(f"{file}: valid")


@config_app.command("show", cls=Command)
def config_show(config: Optional[Path] = ConfigOpt, preset: Optional[str] = PresetOpt,
                set_: Optional[List[str]] = SetOpt, quiet: bool = QuietOpt,
                verbose: bool = VerboseOpt, debug: bool = DebugOpt):
    """The resolved config (defaults, then the file, then --set), as YAML."""
    report = Report(debug, quiet, verbose)
    try:
        from topgrasp.config import to_yaml

        text = to_yaml(_config(config, preset, set_))
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    typer.echo(text, nl=False)


@config_app.command("presets", cls=Command)
def config_presets(quiet: bool = QuietOpt, verbose: bool = VerboseOpt,
                   debug: bool = DebugOpt):
    """The configs shipped with topgrasp (for --preset NAME), one per line with what it is."""
    from topgrasp.presets import presets

    Report(debug, quiet, verbose)  # the list is the data: printed with --quiet too

    for name, description in presets().items():
        typer.echo(f"{name}: {description}")


@app.command(cls=Command)
def synth(output: Path = typer.Option(Path("data/samples"), "--output", "-o",
                                      help="Directory for the scenes and their ground truth."),
          seed: int = typer.Option(0, "--seed", help="Noise seed (the samples); the first "
                                   "layout seed (the failure modes)."),
          suite: Suites = typer.Option("samples", "--suite", metavar=choices(Suites), help="'samples' (the bundled "
                                    "scenes) or 'failure-modes' (one folder per way real "
                                    "clutter goes wrong, for topgrasp eval)."),
          seeds: int = typer.Option(3, "--seeds", help="Failure modes: layouts of each "
                                    "kind (1 or more)."),
          quiet: bool = QuietOpt,
          verbose: bool = VerboseOpt,
          debug: bool = DebugOpt):
    """Write synthetic scenes (PLY) with their ground-truth JSON sidecars."""
    from topgrasp.errors import ConfigError

    report = Report(debug, quiet, verbose)
    if seeds < 1:
        raise typer.Exit(report.fail(ConfigError(f"--seeds must be 1 or more; got {seeds}")))
    try:
        check_folder(output, "synth writes a folder of scenes")
        from topgrasp.synth import write_failure_modes, write_samples

        written = (write_samples(output, seed=seed) if suite == "samples" else
                   write_failure_modes(output, seeds=range(seed, seed + seeds)))
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    for path in written:
        report.note(f"wrote {path}")


DatasetArg = typer.Argument(..., help="A labelled-grasp folder (labels.json + clouds).")
FeaturesOpt = typer.Option("planar", "--features", metavar=choices(Features), help="'planar', 'ellipsoid' (the paper's "
                           "26 normals) or 'ellipsoid-unit' (the same, scaled to unit length).")
NeighboursOpt = typer.Option(30, "--k", help="Neighbours of a grasp point.")


@learn_app.command("cv", cls=Command)
def learn_cv(
    dataset: Path = DatasetArg,
    features: Features = FeaturesOpt,
    model: Models = typer.Option("lr", "--model", metavar=choices(Models), help="'lr' or 'lwr'."),
    weights: Weights = typer.Option("gaussian", "--weights", metavar=choices(Weights), help="LWR weights: 'gaussian', "
                                "'boundary' (the paper's special weights) or 'geometry' "
                                "(similar local geometry)."),
    orient: Orientations = typer.Option("none", "--orient", metavar=choices(Orientations), help="'none', 'oracle' (the paper's "
                               "modified PCA: reads the test labels), 'label-free' or "
                               "'sign-free' (regresses y y^T; planar only)."),
    folds: int = typer.Option(20, "--folds", help="Cross-validation folds."),
    neighbours: int = NeighboursOpt,
    tau: float = typer.Option(0.8, "--tau", help="Gaussian weights' bandwidth, metres."),
    boundary_k: float = typer.Option(30.0, "--boundary-k", help="Special weights' steepness "
                                     "about the 0.35 m reach boundary, 1/m."),
    seed: int = typer.Option(0, "--seed", help="Seed of the fold split."),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Cross-validated error, in degrees, of one setting."""
    report = Report(debug, quiet, verbose)
    try:
        from topgrasp.errors import ConfigError
        from topgrasp.learn.dataset import load_dataset
        from topgrasp.learn.experiment import cross_validation

        _check_learn_choices(features, orient, folds, neighbours)
        if not (tau > 0 and boundary_k > 0):
            raise ConfigError(f"--tau {tau} / --boundary-k {boundary_k}: both must be > 0")
        result = cross_validation(load_dataset(dataset), features, model, weights, orient,
                                  folds, seed, neighbours, tau, boundary_k)
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    typer.echo(f"{result['n']} examples, {result['setting']['folds']}-fold: mean error "
               f"{result['mean_error_deg']:.1f} deg, median {result['median_error_deg']:.1f} deg"
               + (" (oracle orientation: reads the test labels)" if orient == "oracle" else ""))


@learn_app.command("table", cls=Command)
def learn_table(
    dataset: Path = DatasetArg,
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="Directory for "
                                          "table.json and table.md, made if missing (default: "
                                          "only print)."),
    folds: int = typer.Option(20, "--folds", help="Cross-validation folds."),
    neighbours: int = NeighboursOpt,
    seed: int = typer.Option(0, "--seed", help="Seed of the fold split."),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """The paper's Table I (mean error in degrees), plus label-free and sign-free rows and
    a no-learning baseline."""
    report = Report(debug, quiet, verbose)
    try:
        if output is not None:
            check_folder(output, "learn table writes table.json and table.md there")
            check_outputs([output / "table.json", output / "table.md"], _learn_inputs(dataset))
        from topgrasp.io.atomic import atomic_output, new_folder, output_set
        from topgrasp.learn.dataset import load_dataset
        from topgrasp.learn.experiment import table, table_markdown

        _check_learn_choices("planar", "none", folds, neighbours)
        doc = table(load_dataset(dataset), folds, seed, neighbours)
        text = table_markdown(doc)
        if output is not None:
            with new_folder(output), output_set():  # the table as JSON and Markdown: together
                with atomic_output(output / "table.json") as tmp:
                    tmp.write_text(json.dumps(doc, indent=1) + "\n")
                with atomic_output(output / "table.md") as tmp:
                    tmp.write_text(text)
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    if output is None or not quiet:  # without -o the table is what was asked for
        typer.echo(text, nl=False)


@learn_app.command("train", cls=Command)
def learn_train(
    dataset: Path = DatasetArg,
    output: Path = typer.Option(..., "--output", "-o", help="The model file (JSON) to write."),
    features: Features = FeaturesOpt,
    model: Models = typer.Option("lwr", "--model", metavar=choices(Models), help="'lr' or 'lwr'."),
    weights: Weights = typer.Option("geometry", "--weights", metavar=choices(Weights), help="LWR weights: 'geometry', "
                                "'gaussian' or 'boundary'."),
    orient: Orientations = typer.Option("sign-free", "--orient", metavar=choices(Orientations), help="'sign-free', 'label-free' or "
                               "'none' (the oracle needs each new grasp's label)."),
    neighbours: int = NeighboursOpt,
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Train a model for `topgrasp detect --orientation-model`."""
    report = Report(debug, quiet, verbose)
    try:
        check_outputs([output], _learn_inputs(dataset))  # before the imports and the data
        from topgrasp.errors import ConfigError
        from topgrasp.io.atomic import atomic_output, parent_folders
        from topgrasp.learn.dataset import load_dataset
        from topgrasp.learn.experiment import train

        _check_learn_choices(features, orient, 20, neighbours)
        if orient == "oracle":
            raise ConfigError("--orient oracle: it reads the label of every grasp it orients, "
                              "which a new grasp does not have; use sign-free, label-free or none")
        data = load_dataset(dataset)
        doc = train(data, features, model, weights, orient, neighbours)
        with parent_folders([output]), atomic_output(output) as tmp:
            tmp.write_text(json.dumps(doc) + "\n")
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    report.note(f"wrote {output}: {model} on {features} features, {orient} orientation, "
                f"{len(data)} examples")


@learn_app.command("generate", cls=Command)
def learn_generate(
    output: Path = typer.Argument(..., help="Folder to write (labels.json + scene clouds)."),
    grasps: int = typer.Option(80, "--grasps", help="How many labelled grasps."),
    seed: int = typer.Option(0, "--seed", help="Seed of the scenes and the label noise."),
    force: bool = typer.Option(False, "--force", help="Replace the labels.json and scene "
                               "clouds of a set already in OUTPUT (all together)."),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Generate a labelled-grasp set in the second document's setting (as shipped in
    data/samples/grasp_labels)."""
    report = Report(debug, quiet, verbose)
    try:
        from topgrasp.errors import ConfigError

        if grasps < 1:
            raise ConfigError(f"--grasps {grasps}: at least 1")
        check_folder(output, "generate writes a folder (labels.json and the scenes' clouds)",
                     option="OUTPUT")
        from topgrasp.learn.dataset import generate, generated_files

        files = generated_files(output, grasps)
        if output.is_dir():
            check_outputs(files, [], option="OUTPUT")
        there = [p for p in reversed(files) if p.exists()]  # labels.json first
        if there and not force:
            raise ConfigError(f"OUTPUT {there[0]}: exists already (a set generated before?); "
                              f"--force replaces it, or generate into another folder")
        made = generate(output, n_grasps=grasps, seed=seed)
    except Exception as e:  # noqa: BLE001
        raise typer.Exit(report.fail(e))
    report.note(f"wrote {made.labels_json}: {len(made.labels)} grasps in {len(made.clouds)} "
                f"scenes")


def _learn_inputs(dataset: Path) -> List[Path]:
    """The files of a labelled-grasp folder that an output must not replace: labels.json
    and the clouds beside it."""
    return [dataset / "labels.json", *sorted(dataset.glob("*.ply")),
            *sorted(dataset.glob("*.pcd"))]


def _check_learn_choices(features, orient, folds, neighbours) -> None:
    """What the option types cannot say (each choice is one of its Literal's already)."""
    from topgrasp.errors import ConfigError

    if orient == "sign-free" and features != "planar":
        raise ConfigError(f"--orient sign-free works on planar features, not {features!r}")
    if folds < 2:
        raise ConfigError(f"--folds {folds}: at least 2")
    if neighbours < 3:
        raise ConfigError(f"--k {neighbours}: at least 3 neighbours span a plane")


class Stopped(BaseException):
    """A stop signal arrived: unwinds like KeyboardInterrupt, through every cleanup (the
    temporary files of atomic_output), past the commands' `except Exception`."""

    def __init__(self, number: int):
        super().__init__(number)
        self.number = number


def stop_behind(error: BaseException) -> Optional[BaseException]:
    """The stop signal behind `error`, if one caused it. A signal arriving while a C
    extension initializes comes back wrapped: pybind11 (open3d) turns it into
    "ImportError: initialization failed", raised from the Stopped."""
    while error is not None:
        if isinstance(error, (Stopped, KeyboardInterrupt)):
            return error
        error = error.__cause__ or error.__context__
    return None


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
        typer.echo(f"{PROG}: {'interrupted' if number == signal.SIGINT else 'stopped'} "
                   f"({signal.Signals(number).name})", err=True)
        sys.exit(128 + number)
