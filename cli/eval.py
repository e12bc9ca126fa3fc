"""`topgrasp eval`: the pipeline run and scored over a folder of scans, or two runs compared."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import typer

from cli.app import (
    EXIT_BELOW_BAR,
    EXIT_FAILED,
    EXIT_OK,
    ConfigOpt,
    DebugOpt,
    PresetOpt,
    QuietOpt,
    Report,
    SetOpt,
    VerboseOpt,
    app,
    check_folder,
    check_outputs,
    choices,
    resolve_config,
)

# Written out, not imported: eval/runner.py loads numpy, which --help must not wait for;
# tests/test_cli_ux.py keeps it equal to the runner's EXECUTORS.
Executors = Literal["process", "dask"]
# what eval/runner.py's messages call the settings these flags set
FLAGS = {
    "workers": "--workers",
    "executor": "--executor",
    "scheduler": "--scheduler",
    "noise_seeds": "--noise-seeds",
    "noise_sigma": "--noise-sigma",
    "bars": "--fail-under",
    "simulate": "--simulate",
}


@app.command("eval")
def eval_(
    dataset: Path | None = typer.Argument(
        None, help="A folder of PLY/PCD scans (searched recursively); not with --compare."
    ),
    output: Path = typer.Option(
        Path("eval"),
        "--output",
        "-o",
        help="Directory for report.json, report.md and the PNG figures (created if missing).",
    ),
    compare: tuple[Path, Path] | None = typer.Option(
        None,
        "--compare",
        metavar="A B",
        help="Instead of running: print what changed from "
        "report A to report B (two report.json files).",
    ),
    config: Path | None = ConfigOpt,
    preset: str | None = PresetOpt,
    set_: list[str] | None = SetOpt,
    workers: int = typer.Option(1, "--workers", help="Scans processed in parallel processes."),
    executor: Executors = typer.Option(
        "process",
        "--executor",
        metavar=choices(Executors),
        help="'process' (local, --workers) or 'dask': run the scans on the cluster at --scheduler.",
    ),
    scheduler: str | None = typer.Option(
        None,
        "--scheduler",
        metavar="<address>",
        help="The dask.distributed scheduler's address (tcp://host:8786).",
    ),
    fail_under: list[str] | None = typer.Option(
        None,
        "--fail-under",
        metavar="<metric=value>",
        help="Exit 4 when the overall score is below (repeatable; e.g. f_measure=0.8).",
    ),
    noise_seeds: int = typer.Option(
        0,
        "--noise-seeds",
        metavar="K",
        help="Also run each "
        "scan on K copies with depth noise and report how far "
        "each object's top grasp moves (0: off).",
    ),
    noise_sigma: float = typer.Option(
        0.001,
        "--noise-sigma",
        metavar="METRES",
        help="The noise of --noise-seeds: Gaussian, along each point's ray from the sensor.",
    ),
    simulate: bool = typer.Option(
        False,
        "--simulate",
        help="Also try every grasp in the MuJoCo simulator on the scan's ground-truth "
        "sidecar (close, lift, shake; the config's sim section): success per object kind. "
        "Needs pip install 'topgrasp[sim]'.",
    ),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Run and score the pipeline over a folder of scans, or --compare two runs.

    Scans with a per-point `label` field are scored (segmentation, grasps); others are timed.
    With --noise-seeds K, each scan also runs on K noisy copies: how far its top grasps move.
    With --simulate, every grasp is tried in a physics simulator: does it hold?
    """
    import json

    from rich.console import Console
    from rich.progress import BarColumn, Progress, TimeRemainingColumn

    report = Report(debug, quiet, verbose, flags=FLAGS)
    if compare is not None or dataset is None:
        compare_runs(dataset, compare, report)
        return
    with report.guard():
        check_folder(output, "eval writes a folder of reports")  # before the imports
        from topgrasp.eval.figures import FIGURES, write_figures
        from topgrasp.eval.runner import (
            check_bars,
            check_executor,
            check_noise,
            check_simulate,
            markdown,
            parse_bars,
            run_eval,
        )
        from topgrasp.eval.tables import sim_table, stability_lines, summary_table
        from topgrasp.io.atomic import atomic_output, new_folder, output_set
        from topgrasp.pipeline import check_config

        if output.is_dir():
            check_outputs([output / name for name in ("report.json", "report.md", *FIGURES)], [])
        cfg = resolve_config(config, preset, set_)
        check_config(cfg)
        check_executor(workers, executor, scheduler)
        check_noise(noise_seeds, noise_sigma)
        check_simulate(simulate)
        bars = parse_bars(fail_under or [])
        # on stderr, and only on a terminal: stdout holds only the results, and a script's
        # log gets no bar (nor the blank line a stopped bar leaves)
        progress_console = Console(stderr=True)
        with Progress(
            "[progress.description]{task.description}",
            BarColumn(),
            "{task.completed}/{task.total}",
            TimeRemainingColumn(),
            console=progress_console,
            transient=True,
            disable=quiet or not progress_console.is_terminal,
        ) as bar:
            task = bar.add_task("scans", total=None)
            doc = run_eval(
                dataset,
                cfg,
                workers,
                progress=lambda done, total: bar.update(task, completed=done, total=total),
                executor=executor,
                scheduler=scheduler,
                noise_seeds=noise_seeds,
                noise_sigma=noise_sigma,
                simulate=simulate,
            )
        missed = check_bars(doc, bars)
        # made only now, so a failed run leaves nothing; the reports and figures of one
        # run are one set, replaced together
        with new_folder(output), output_set():
            with atomic_output(output / "report.json") as tmp:
                tmp.write_text(json.dumps(doc, indent=1) + "\n")
            figures = [path.name for path in write_figures(doc, output)]
            with atomic_output(output / "report.md") as tmp:
                tmp.write_text(markdown(doc, figures))
    for row in doc["scans"]:
        if "seconds" in row:
            report.detail(f"{row['path']}: {row['seconds'] * 1000:.0f} ms")
    if not quiet:
        console = report.console()
        console.print(summary_table(doc))
        for renderable in stability_lines(doc) + sim_table(doc):
            console.print(renderable)
    for failure in doc["failures"]:
        typer.echo(f"failed: {failure['path']}: {failure['error']}", err=True)
    report.note(f"wrote {output / 'report.json'}, " + ", ".join(["report.md", *figures]))
    for line in missed:
        typer.echo(f"topgrasp: below the bar: {line}", err=True)
    raise typer.Exit(EXIT_BELOW_BAR if missed else EXIT_FAILED if doc["failures"] else EXIT_OK)


def compare_runs(dataset: Path | None, reports: tuple[Path, Path] | None, report: Report) -> None:
    """`eval --compare A B`: print what changed from run A to run B."""
    from rich.console import Console

    with report.guard():
        from topgrasp.errors import ConfigError
        from topgrasp.eval.compare import compare
        from topgrasp.eval.tables import compare_tables
        from topgrasp.io.results import read_document

        if reports is None:
            raise ConfigError(
                "eval needs a DATASET folder to run on, or --compare A B (two report.json files)"
            )
        if dataset is not None:
            raise ConfigError(f"eval: a DATASET ({dataset}) or --compare, not both")
        changes = compare(*(read_document(p, "eval_report") for p in reports))
    console = Console(highlight=False)
    for renderable in compare_tables(changes, *map(str, reports)):
        console.print(renderable)
