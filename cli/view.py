"""`topgrasp view`: a picture of a scene from its grasps JSON and its scan."""

from __future__ import annotations

from pathlib import Path

import typer

from cli.app import DebugOpt, QuietOpt, Report, VerboseOpt, app, check_outputs


@app.command()
def view(
    result: Path = typer.Argument(..., help="A grasps JSON that 'topgrasp detect' wrote."),
    output: Path | None = typer.Option(
        None,
        "--output",
        "-o",
        help="A .png (the sensor's view and a top-down view) or an "
        "interactive 3-D .html (default: RESULT with the suffix .png).",
    ),
    cloud: Path | None = typer.Option(
        None,
        "--cloud",
        help="The scan the grasps were found in (default: the JSON's "
        "input.path, as given or relative to the JSON's folder); its sha256 must match.",
    ),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Draw a scene from its grasps JSON and its scan."""
    report = Report(debug, quiet, verbose, flags={"cloud_path": "--cloud"})
    with report.guard():
        from topgrasp.io.results import read_document
        from topgrasp.pipeline import document_scene
        from topgrasp.viz import check_kind, scene_cloud, write_picture

        target = result.with_suffix(".png") if output is None else output
        check_kind(target, "--output")
        check_outputs([target], [result] + ([] if cloud is None else [cloud]))
        from topgrasp.io.atomic import parent_folders

        doc = read_document(result)
        with parent_folders([target]):
            write_picture(target, doc, *document_scene(doc, scene_cloud(doc, result, cloud)))
    report.note(f"wrote {target}")
