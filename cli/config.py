"""`topgrasp config`: check, show and list pipeline configurations."""

from __future__ import annotations

from pathlib import Path

import typer

from cli.app import (
    ConfigOpt,
    DebugOpt,
    PresetOpt,
    QuietOpt,
    Report,
    SetOpt,
    VerboseOpt,
    config_app,
    resolve_config,
)


@config_app.command("validate")
def config_validate(
    file: Path = typer.Argument(..., help="A YAML config."),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Check a config file: exit 0 when valid, 2 with the first problem otherwise."""
    report = Report(debug, quiet, verbose)
    with report.guard():
        from topgrasp.pipeline import check_config

        # and the files it names (the orientation model)
        check_config(resolve_config(file, None, []))
    report.note(f"{file}: valid")


@config_app.command("show")
def config_show(
    config: Path | None = ConfigOpt,
    preset: str | None = PresetOpt,
    set_: list[str] | None = SetOpt,
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """The resolved config (defaults, then the file, then --set), as YAML."""
    report = Report(debug, quiet, verbose)
    with report.guard():
        from topgrasp.config import to_yaml

        text = to_yaml(resolve_config(config, preset, set_))
    typer.echo(text, nl=False)


@config_app.command("presets")
def config_presets(quiet: bool = QuietOpt, verbose: bool = VerboseOpt, debug: bool = DebugOpt):
    """The configs shipped with topgrasp (for --preset NAME), one per line with what it is."""
    from topgrasp.presets import presets

    Report(debug, quiet, verbose)  # the list is the data: printed with --quiet too

    for name, description in presets().items():
        typer.echo(f"{name}: {description}")
