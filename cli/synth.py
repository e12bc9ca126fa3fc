"""`topgrasp synth`: synthetic scenes with their ground truth."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import typer

from cli.app import DebugOpt, QuietOpt, Report, VerboseOpt, app, check_folder, choices

Suites = Literal["samples", "failure-modes"]


@app.command()
def synth(
    output: Path = typer.Option(
        Path("data/samples"),
        "--output",
        "-o",
        help="Directory for the scenes and their ground truth.",
    ),
    seed: int = typer.Option(
        0, "--seed", help="Noise seed (the samples); the first layout seed (the failure modes)."
    ),
    suite: Suites = typer.Option(
        "samples",
        "--suite",
        metavar=choices(Suites),
        help="'samples' (the bundled scenes) or 'failure-modes' "
        "(one folder per way real clutter goes wrong, for "
        "topgrasp eval).",
    ),
    seeds: int = typer.Option(
        3, "--seeds", help="Failure modes: layouts of each kind (1 or more)."
    ),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Write synthetic scenes (PLY) with their ground-truth JSON sidecars."""
    report = Report(debug, quiet, verbose)
    with report.guard():
        from topgrasp.errors import ConfigError

        if seeds < 1:
            raise ConfigError(f"--seeds must be 1 or more; got {seeds}")
        check_folder(output, "synth writes a folder of scenes")
        from topgrasp.synth import write_failure_modes, write_samples

        written = (
            write_samples(output, seed=seed)
            if suite == "samples"
            else write_failure_modes(output, seeds=range(seed, seed + seeds))
        )
    for path in written:
        report.note(f"wrote {path}")
