"""`topgrasp sim`: the grasps of a grasps JSON tried in a physics simulator (the `sim` extra)."""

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
    app,
    check_outputs,
    resolve_config,
)


@app.command()
def sim(
    result: Path = typer.Argument(..., help="A grasps JSON that 'topgrasp detect' wrote."),
    truth: Path | None = typer.Option(
        None,
        "--truth",
        help="The scan's ground-truth sidecar (default: <scan stem>.gt.json beside the scan "
        "the JSON names, or in the JSON's folder; topgrasp synth writes one).",
    ),
    output: Path | None = typer.Option(
        None,
        "--output",
        "-o",
        help="Where the outcomes go (default: RESULT with the suffix .sim.json).",
    ),
    config: Path | None = ConfigOpt,
    preset: str | None = PresetOpt,
    overrides: list[str] | None = SetOpt,
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Try every grasp in MuJoCo: close, lift, shake; held or not, and why.

    The gripper is the one the grasps were planned for (the JSON's config); the trial is
    the config's `sim` section (topgrasp stages show sim).
    """
    report = Report(debug, quiet, verbose, flags={"truth": "--truth"})
    with report.guard():
        from topgrasp.sim.trial import require_mujoco

        require_mujoco()  # before any file is read: without the extra nothing can run
        cfg = resolve_config(config, preset, overrides)
        target = result.with_suffix(".sim.json") if output is None else output
        check_outputs([target], [result] + ([] if truth is None else [truth]))
        import json

        from topgrasp.io.atomic import atomic_output, parent_folders
        from topgrasp.io.jsonfile import read_json
        from topgrasp.io.results import read_document
        from topgrasp.sim.results import sidecar_path, simulate_document

        doc = read_document(result)
        truth = sidecar_path(doc, result) if truth is None else truth
        sidecar = read_json(truth)
        out = simulate_document(doc, sidecar, cfg.sim, str(truth))
        with parent_folders([target]), atomic_output(target) as tmp:
            tmp.write_text(json.dumps(out, indent=1) + "\n")
    if not quiet:
        _print(report, out)
    report.note(f"wrote {target}")


def _print(report: Report, doc: dict) -> None:
    from rich.table import Table

    table = Table(box=None, pad_edge=False)
    for name in ("object", "rank", "truth", "held", "why", "phase", "moved mm", "turned °"):
        table.add_column(name, justify="right" if name.endswith(("mm", "°")) else "left")
    for g in doc["grasps"]:
        table.add_row(
            str(g["object"]),
            str(g["rank"]),
            g["truth"],
            "yes" if g["held"] else "no",
            g["reason"] or "",
            g["phase"] or "",
            f"{g['moved_mm']:.1f}",
            f"{g['turned_deg']:.1f}",
        )
    console = report.console()
    console.print(table)
    top1, every = doc["summary"]["top1"], doc["summary"]["all"]
    console.print(
        f"held: top-1 {top1['held']}/{top1['n']}, all grasps {every['held']}/{every['n']}"
    )
