"""`topgrasp learn`: the closing direction learnt from local geometry (cross-validation,
the paper's table, a model for detect, labelled sets)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import typer

from cli.app import (
    DebugOpt,
    QuietOpt,
    Report,
    VerboseOpt,
    check_folder,
    check_outputs,
    choices,
    learn_app,
)
from topgrasp.learn.settings import FEATURES, MODELS, ORIENTATIONS, TRAINING, WEIGHTS, LearnSettings
from topgrasp.options import fields_of

# The choices as types, so that --help lists them and Click refuses others (exit 2).
Features = Literal[FEATURES]
Models = Literal[MODELS]
Weights = Literal[WEIGHTS]
Orientations = Literal[ORIENTATIONS]
# The flag of each setting the library's messages name (LearnSettings', generate's).
FLAGS = {
    "features": "--features",
    "model": "--model",
    "weights": "--weights",
    "orientation": "--orient",
    "folds": "--folds",
    "neighbours": "--k",
    "tau": "--tau",
    "boundary_k": "--boundary-k",
    "seed": "--seed",
    "n_grasps": "--grasps",
}
DECLARED = {name: constraint for name, _, _, _, constraint in fields_of(LearnSettings)}


def flag(setting: str, defaults: LearnSettings = LearnSettings()):
    """The option setting LearnSettings' `setting`: its default (`defaults`'), help and
    choices are the setting's own."""
    declared = DECLARED[setting]
    shown = choices(Literal[declared.choices]) if declared.choices else None
    return typer.Option(
        getattr(defaults, setting), FLAGS[setting], metavar=shown, help=declared.doc
    )


DatasetArg = typer.Argument(..., help="A labelled-grasp folder (labels.json + clouds).")


@learn_app.command("cv")
def learn_cv(
    dataset: Path = DatasetArg,
    features: Features = flag("features"),
    model: Models = flag("model"),
    weights: Weights = flag("weights"),
    orientation: Orientations = flag("orientation"),
    folds: int = flag("folds"),
    neighbours: int = flag("neighbours"),
    tau: float = flag("tau"),
    boundary_k: float = flag("boundary_k"),
    seed: int = flag("seed"),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Cross-validated error, in degrees, of one setting."""
    report = Report(debug, quiet, verbose, flags=FLAGS)
    with report.guard():
        settings = LearnSettings(
            features, model, weights, orientation, folds, neighbours, tau, boundary_k, seed
        )  # checked before the data is read
        from topgrasp.learn.experiment import cross_validation
        from topgrasp.learn.labels import load_dataset

        result = cross_validation(load_dataset(dataset), settings)
    typer.echo(
        f"{result['n']} examples, {result['setting']['folds']}-fold: mean error "
        f"{result['mean_error_deg']:.1f} deg, median {result['median_error_deg']:.1f} deg"
        + (" (oracle orientation: reads the test labels)" if orientation == "oracle" else "")
    )


@learn_app.command("table")
def learn_table(
    dataset: Path = DatasetArg,
    output: Path | None = typer.Option(
        None,
        "--output",
        "-o",
        help="Directory for table.json and table.md, made if missing (default: only print).",
    ),
    folds: int = flag("folds"),
    neighbours: int = flag("neighbours"),
    seed: int = flag("seed"),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """The paper's Table I (mean error in degrees), plus label-free and sign-free rows and
    a no-learning baseline."""
    import json

    report = Report(debug, quiet, verbose, flags=FLAGS)
    with report.guard():
        if output is not None:
            check_folder(output, "learn table writes table.json and table.md there")
            check_outputs([output / "table.json", output / "table.md"], _learn_inputs(dataset))
        settings = LearnSettings(folds=folds, neighbours=neighbours, seed=seed)
        from topgrasp.io.atomic import atomic_output, new_folder, output_set
        from topgrasp.learn.experiment import table, table_markdown
        from topgrasp.learn.labels import load_dataset

        doc = table(load_dataset(dataset), settings)
        text = table_markdown(doc)
        if output is not None:
            with new_folder(output), output_set():  # the table as JSON and Markdown: together
                with atomic_output(output / "table.json") as tmp:
                    tmp.write_text(json.dumps(doc, indent=1) + "\n")
                with atomic_output(output / "table.md") as tmp:
                    tmp.write_text(text)
    if output is None or not quiet:  # without -o the table is what was asked for
        typer.echo(text, nl=False)


@learn_app.command("train")
def learn_train(
    dataset: Path = DatasetArg,
    output: Path = typer.Option(..., "--output", "-o", help="The model file (JSON) to write."),
    features: Features = flag("features", TRAINING),
    model: Models = flag("model", TRAINING),
    weights: Weights = flag("weights", TRAINING),
    orientation: Orientations = flag("orientation", TRAINING),
    neighbours: int = flag("neighbours", TRAINING),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Train a model for `topgrasp detect --orientation-model`."""
    import json

    report = Report(debug, quiet, verbose, flags=FLAGS)
    with report.guard():
        check_outputs([output], _learn_inputs(dataset))  # before the imports and the data
        settings = LearnSettings(features, model, weights, orientation, neighbours=neighbours)
        from topgrasp.io.atomic import atomic_output, parent_folders
        from topgrasp.learn.experiment import train
        from topgrasp.learn.labels import load_dataset

        data = load_dataset(dataset)
        doc = train(data, settings)
        with parent_folders([output]), atomic_output(output) as tmp:
            tmp.write_text(json.dumps(doc) + "\n")
    report.note(
        f"wrote {output}: {model} on {features} features, {orientation} orientation, "
        f"{len(data)} examples"
    )


@learn_app.command("generate")
def learn_generate(
    output: Path = typer.Argument(..., help="Folder to write (labels.json + scene clouds)."),
    grasps: int = typer.Option(80, "--grasps", help="How many labelled grasps."),
    seed: int = typer.Option(0, "--seed", help="Seed of the scenes and the label noise."),
    force: bool = typer.Option(
        False,
        "--force",
        help="Replace the labels.json and scene clouds of a set already in OUTPUT (all together).",
    ),
    quiet: bool = QuietOpt,
    verbose: bool = VerboseOpt,
    debug: bool = DebugOpt,
):
    """Generate a labelled-grasp set in the second document's setting (as shipped in
    data/samples/grasp_labels)."""
    report = Report(debug, quiet, verbose, flags=FLAGS)
    with report.guard():
        from topgrasp.errors import ConfigError

        check_folder(
            output, "generate writes a folder (labels.json and the scenes' clouds)", option="OUTPUT"
        )
        from topgrasp.learn.generate import generate, generated_files

        files = generated_files(output, grasps)
        if output.is_dir():
            check_outputs(files, [], option="OUTPUT")
        there = [p for p in reversed(files) if p.exists()]  # labels.json first
        if there and not force:
            raise ConfigError(
                f"OUTPUT {there[0]}: exists already (a set generated before?); "
                f"--force replaces it, or generate into another folder"
            )
        made = generate(output, n_grasps=grasps, seed=seed)
    report.note(f"wrote {made.labels_json}: {len(made.labels)} grasps in {len(made.clouds)} scenes")


def _learn_inputs(dataset: Path) -> list[Path]:
    """The files of a labelled-grasp folder that an output must not replace: labels.json
    and the clouds beside it."""
    return [dataset / "labels.json", *sorted(dataset.glob("*.ply")), *sorted(dataset.glob("*.pcd"))]
