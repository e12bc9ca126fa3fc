"""`topgrasp stage`, one stage alone, and `topgrasp stages`: what the stages are."""

from __future__ import annotations

from pathlib import Path

import typer

from cli.app import (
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
    resolve_config,
    stages_app,
)


@app.command()
def stage(
    name: str = typer.Argument(..., help="The stage (see `topgrasp stages list`)."),
    input: Path = typer.Argument(..., help="A PLY/PCD scan, or what an earlier stage wrote."),
    output: Path = typer.Option(
        ..., "--output", "-o", help="The stage file to write (for 'write': the grasps JSON)."
    ),
    config: Path | None = ConfigOpt,
    preset: str | None = PresetOpt,
    set_: list[str] | None = SetOpt,
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Run one stage alone; run them all in turn to get what `detect` gives.

    A scene that has already failed (its status says why) passes through unchanged, as in
    `detect`. Exit codes as for `detect`: `write` exits 3 when no object got a grasp.
    """
    report = Report(debug, quiet, verbose)
    with report.guard():
        check_outputs([output], [input])  # before the stages' imports
        from topgrasp.errors import ConfigError
        from topgrasp.registry import STAGES

        if name not in STAGES:
            raise ConfigError(f"unknown stage {name!r}; valid: " + ", ".join(STAGES))
        cfg = resolve_config(config, preset, set_)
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
    report.note(f"{name}: {'skipped, ' if skipped else ''}{scene.status}; wrote {output}")
    if not skipped:
        report.detail(f"{name} {scene.history[-1].seconds * 1000:.0f} ms")
    got_grasp = any(obj.grasps for obj in scene.objects or ())
    raise typer.Exit(EXIT_NO_GRASP if name == "write" and not got_grasp else EXIT_OK)


@stages_app.command("list")
def stages_list(quiet: bool = QuietOpt, verbose: bool = VerboseOpt, debug: bool = DebugOpt):
    """The stages in pipeline order, one per line."""
    from topgrasp.registry import STAGES

    Report(debug, quiet, verbose)  # the list is the data: printed with --quiet too

    for name in STAGES:
        typer.echo(name)


@stages_app.command("show")
def stages_show(
    name: str = typer.Argument(..., help="A stage name, 'gripper' or 'robot'."),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """A stage's summary, inputs, outputs and options with defaults and meaning (or the
    gripper's, which the grasp and quality stages share, or the robot's)."""
    from rich.console import Console
    from rich.table import Table

    report = Report(debug, quiet, verbose)
    with report.guard():
        from topgrasp.config import SECTIONS, describe, section_summary
        from topgrasp.registry import STAGES

        options = describe(name)
    console = Console()
    if name in SECTIONS:
        console.print(f"[bold]{name}[/bold]: {section_summary(name)}")
    else:
        info = STAGES[name]
        console.print(f"[bold]{name}[/bold]: {info.summary}")
        console.print(
            f"needs: {', '.join(sorted(info.requires)) or '-'};  "
            f"gives: {', '.join(sorted(info.provides)) or '-'}"
        )
        if info.doc:
            console.print(info.doc, markup=False, highlight=False)
    from topgrasp.options import yaml_value

    table = Table("option", "default", "allowed", "meaning")
    for column in table.columns:  # folded, never cut short with an ellipsis
        column.overflow = "fold"
    for option, allowed, default, doc in options:
        table.add_row(option, yaml_value(default), allowed, doc)
    console.print(table)
