"""`topgrasp detect`: the pipeline on each scene, its grasps written and shown as a table."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Literal

import typer

from cli.app import (
    EXIT_FAILED,
    EXIT_NO_GRASP,
    EXIT_OK,
    ConfigOpt,
    DebugOpt,
    PresetOpt,
    QuietOpt,
    Report,
    SetOpt,
    VerboseOpt,
    app,
    check_outputs,
    choices,
    resolve_config,
)

# The fixed choices, as types, so that --help lists them and Click refuses others (exit 2).
Formats = Literal["json", "graspnet"]


@app.command()
def detect(
    scenes: list[Path] = typer.Argument(
        ..., help="PLY or PCD files; '-' reads one from stdin (PLY or PCD, by its header)."
    ),
    output: str | None = typer.Option(
        None,
        "--output",
        "-o",
        metavar="<path>",
        help="With one scene: the grasps JSON file "
        "(default <scene>.grasps.json here), or a directory if it ends with '/'; '-' writes "
        "the JSON to stdout and nothing else there (no report or array; the default for a "
        "scene from stdin). With several: a directory (default: here). Missing folders are "
        "made.",
    ),
    config: Path | None = ConfigOpt,
    preset: str | None = PresetOpt,
    set_: list[str] | None = SetOpt,
    format: Formats = typer.Option(
        "json",
        "--format",
        metavar=choices(Formats),
        help="'json', or 'graspnet': also write graspnetAPI's grasp "
        "array beside the JSON (scene.grasps.graspnet.npy).",
    ),
    orientation_model: Path | None = typer.Option(
        None,
        "--orientation-model",
        help="A model from 'topgrasp learn train': each grasp "
        "also gets the closing direction it predicts.",
    ),
    viz: Path | None = typer.Option(
        None,
        "--viz",
        help="With one scene: also draw it, as a .png (the sensor's view and a "
        "top-down view) or an interactive 3-D .html.",
    ),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Find and score grasps in each scene; write grasps JSON and a Markdown report each.

    Each scene's table goes to stdout (to stderr with -o -, which leaves stdout to the JSON).
    A scene without a grasp says why and exits 3; with --quiet, only the exit code does.
    """
    import json
    import tempfile

    from topgrasp.io.stream import STDIN

    report = Report(debug, quiet, verbose)
    to_stdout = output == STDIN or (output is None and [str(s) for s in scenes] == [STDIN])
    report.to_stderr = to_stdout
    with report.guard():
        from topgrasp.errors import ConfigError

        if STDIN in map(str, scenes) and len(scenes) > 1:
            raise ConfigError(f"{STDIN}: stdin holds one scene; detect it alone")
        if to_stdout and (len(scenes) > 1 or format == "graspnet"):
            raise ConfigError(
                f"--output {STDIN}: stdout takes one scene's grasps JSON only"
                + ("" if len(scenes) > 1 else " (no graspnet array)")
            )
        targets = [None] if to_stdout else output_paths(scenes, output)
        # Before the config, which imports every stage (a second): a wrong -o costs no wait.
        check_outputs([t for t in targets if t is not None], scenes)
    # So do scenes that are not there, when there is no config to check first (a config
    # error, exit 2, says that nothing ran: it comes first).
    gone = [missing(s) for s in scenes]
    defaults = not set_ and all(x is None for x in (config, preset, orientation_model, viz))
    if defaults and all(gone):
        for error in gone:
            report.fail(error)
        raise typer.Exit(EXIT_FAILED)
    with report.guard():
        extra = ["write.graspnet=true"] if format == "graspnet" else []
        if orientation_model is not None:
            extra.append(f"orientation.model={json.dumps(str(orientation_model))}")
        cfg = resolve_config(config, preset, (set_ or []) + extra)
        written = [] if to_stdout else check_outputs(targets, scenes, cfg["write"])
        if viz is not None:
            check_viz(viz, scenes, targets, cfg["write"])
            written.append(viz)
        from topgrasp.pipeline import check_config

        check_config(cfg)
    from topgrasp.io.atomic import parent_folders
    from topgrasp.io.results import scene_document

    codes = []
    with (
        tempfile.TemporaryDirectory(prefix="topgrasp-stdin-") as spool_dir,
        parent_folders(written),
    ):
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
                report.detail(
                    "  ".join(f"{t['stage']} {t['seconds'] * 1000:.0f} ms" for t in doc["timings"])
                )
            if viz is not None:
                try:
                    from topgrasp.io.clouds import read_cloud
                    from topgrasp.pipeline import document_scene
                    from topgrasp.viz import write_picture

                    original = read_cloud(scene_path).cloud
                    write_picture(viz, doc, *document_scene(doc, original))
                except Exception as e:  # noqa: BLE001
                    codes.append(report.fail(e, scene_path))
                    continue
                report.note(f"wrote {viz}")
            got_grasp = any(obj["grasps"] for obj in doc["objects"])
            codes.append(EXIT_OK if got_grasp else EXIT_NO_GRASP)
    raise typer.Exit(EXIT_FAILED if EXIT_FAILED in codes else max(codes, default=EXIT_OK))


def missing(scene: Path):
    """The error of a scene file that is not there (as reading it would say), or None."""
    from topgrasp.errors import InputError
    from topgrasp.io.stream import STDIN

    if str(scene) == STDIN or os.path.lexists(scene):
        return None
    return InputError(f"{scene}: no such file")


def detect_one(path: Path, cfg, target: Path | None, shown: str | None):
    """The pipeline on the scan at `path`, written to `target` (None: not written); `shown`,
    when given, is what the results call the input (`-` for a scan spooled from stdin)."""
    from dataclasses import replace

    from topgrasp.io.scene_file import raw_scene
    from topgrasp.pipeline import PIPELINE, Context, detect as run_detect, run_stages

    if shown is None:
        return run_detect(path, cfg, target)
    scene = run_stages(raw_scene(path), PIPELINE, Context(cfg, None))
    scene = replace(scene, source=replace(scene.source, path=shown))
    return scene if target is None else run_stages(scene, ["write"], Context(cfg, target))


def output_paths(scenes: list[Path], output: str | None) -> list[Path]:
    """Where each scene's grasps JSON goes; a usage error when two would collide.

    `output` names a folder when it is one, ends with '/', or there are several scenes (a
    missing folder is made, as for every output); otherwise the one scene's grasps file."""
    from topgrasp.errors import ConfigError

    is_folder = output is not None and (
        Path(output).is_dir() or output.endswith(("/", os.sep)) or len(scenes) > 1
    )
    if output is not None and not is_folder:
        return [Path(output)]
    folder = Path(output or ".")
    if len(scenes) > 1 and (folder.is_file() or folder.suffix.lower() == ".json"):
        raise ConfigError(
            f"--output {output}: with {len(scenes)} scenes, --output must be a "
            f"directory (made if missing)"
        )
    targets = [folder / f"{Path(s).stem}.grasps.json" for s in scenes]
    seen = {}
    for scene, target in zip(scenes, targets):
        if target in seen:
            raise ConfigError(
                f"{seen[target]} and {scene} would both write {target}; "
                f"rename one or run them separately"
            )
        seen[target] = scene
    return targets


def check_viz(viz: Path, scenes: list[Path], targets: list[Path], write_cfg) -> None:
    """A usage error, before anything runs, for a `detect --viz` picture that could not be
    drawn: several scenes, a suffix other than .png or .html, or an unwritable path."""
    from topgrasp.errors import ConfigError
    from topgrasp.stages.write import output_paths as written_by
    from topgrasp.viz import check_kind

    if len(scenes) != 1:
        raise ConfigError(
            f"--viz {viz}: draws one scene, got {len(scenes)}; run detect once "
            f"per scene, or 'topgrasp view' on each grasps JSON"
        )
    check_kind(viz, "--viz")
    check_outputs([viz], scenes, option="--viz")
    if viz.resolve() in {p.resolve() for p in written_by(targets[0], write_cfg)}:
        raise ConfigError(f"--viz {viz}: detect writes its grasps JSON or report there")


# The seed method's metrics keep their prefix: the same grasps have msv/vew/gii of their own.
SHORT = {
    "force_closure": "fc",
    "friction_score": "min mu",
    "epsilon": "eps",
    "seed_msv": "seed msv",
    "seed_vew": "seed vew",
    "seed_gii": "seed gii",
    "principal_axis": "axis",
}
YES_NO = ("force_closure",)  # 0/1 metrics: a yes or no, not a measure


def print_scene(doc, target: Path | None, console) -> None:
    """The scene's objects and grasps as a compact table (centres and poses are in the JSON).
    A terminal too narrow for every column loses the last ones, which a line names, rather
    than every value cut to '…'."""
    from rich import box
    from rich.measure import Measurement
    from rich.table import Table

    from topgrasp.io.report import fmt, has_learned, headline_metrics, summary_rows

    n = len(doc["objects"])
    # the title on a line of its own, never wrapped: a path cut in two cannot be copied
    console.print(
        f"{doc['input']['path']}: {n} object{'' if n == 1 else 's'}, "
        f"{doc['total_seconds'] * 1000:.0f} ms, status {doc['status']}",
        soft_wrap=True,
        highlight=False,
        markup=False,
    )
    metrics = headline_metrics(doc)
    learned = ["learned"] if has_learned(doc) else []  # degrees from the geometric closing
    heads = (
        ["obj", "points", "top m", "grasp", "width m", "score"]
        + [SHORT.get(m, m) for m in metrics]
        + learned
    )
    rows, previous, notes = [], None, []
    for r in summary_rows(doc):
        same = r["object"] == previous  # later grasps of an object: only the grasp columns
        previous = r["object"]
        if r["status"] != "ok" and not same:  # said in full below: too long for a column
            notes.append(f"object {r['object']}: {r['status']}")
        values = r.get("metrics", {})
        rows.append(
            [
                *(
                    ["", "", ""]
                    if same
                    else [str(r["object"]), str(r["points"]), fmt(r["height"], 3)]
                ),
                SHORT.get(r.get("method"), fmt(r.get("method"))),
                fmt(r.get("width"), 3),
                fmt(r.get("score"), 2),
                *[metric_cell(m, values.get(m)) for m in metrics],
                *[fmt(r.get("learned_deg"), 1) for _ in learned],
            ]
        )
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
            notes.insert(
                0, f"({', '.join(heads[shown:])}: no room in this terminal; the JSON has them)"
            )
    for note in notes:
        console.print(note, highlight=False, markup=False)
    if target is not None:
        console.print(f"wrote {target}", style="dim", highlight=False, markup=False)


def metric_cell(name: str, value) -> str:
    from topgrasp.io.report import fmt

    if name in YES_NO and value is not None:
        return "yes" if value else "no"
    return fmt(value, 3)
