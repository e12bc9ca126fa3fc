"""`topgrasp learn`: the closing direction learnt from local geometry (cross-validation,
the paper's table, a model for detect, labelled sets)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import List, Literal, Optional

import typer

from cli.app import Command, DebugOpt, QuietOpt, Report, VerboseOpt, choices, learn_app
from cli.outputs import check_folder, check_outputs

Features = Literal["planar", "ellipsoid", "ellipsoid-unit"]  # learn/experiment.py FEATURES
Models = Literal["lr", "lwr"]
Weights = Literal["gaussian", "boundary", "geometry"]  # learn/crossval.py WEIGHTS
Orientations = Literal["none", "oracle", "label-free", "sign-free"]  # ...ORIENTATIONS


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
    with report.guard():
        from topgrasp.errors import ConfigError
        from topgrasp.learn.labels import load_dataset
        from topgrasp.learn.experiment import cross_validation

        _check_learn_choices(features, orient, folds, neighbours)
        if not (tau > 0 and boundary_k > 0):
            raise ConfigError(f"--tau {tau} / --boundary-k {boundary_k}: both must be > 0")
        result = cross_validation(load_dataset(dataset), features, model, weights, orient,
                                  folds, seed, neighbours, tau, boundary_k)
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
    with report.guard():
        if output is not None:
            check_folder(output, "learn table writes table.json and table.md there")
            check_outputs([output / "table.json", output / "table.md"], _learn_inputs(dataset))
        from topgrasp.io.atomic import atomic_output, new_folder, output_set
        from topgrasp.learn.labels import load_dataset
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
    with report.guard():
        check_outputs([output], _learn_inputs(dataset))  # before the imports and the data
        from topgrasp.errors import ConfigError
        from topgrasp.io.atomic import atomic_output, parent_folders
        from topgrasp.learn.labels import load_dataset
        from topgrasp.learn.experiment import train

        _check_learn_choices(features, orient, 20, neighbours)
        if orient == "oracle":
            raise ConfigError("--orient oracle: it reads the label of every grasp it orients, "
                              "which a new grasp does not have; use sign-free, label-free or none")
        data = load_dataset(dataset)
        doc = train(data, features, model, weights, orient, neighbours)
        with parent_folders([output]), atomic_output(output) as tmp:
            tmp.write_text(json.dumps(doc) + "\n")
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
    with report.guard():
        from topgrasp.errors import ConfigError

        if grasps < 1:
            raise ConfigError(f"--grasps {grasps}: at least 1")
        check_folder(output, "generate writes a folder (labels.json and the scenes' clouds)",
                     option="OUTPUT")
        from topgrasp.learn.generate import generate, generated_files

        files = generated_files(output, grasps)
        if output.is_dir():
            check_outputs(files, [], option="OUTPUT")
        there = [p for p in reversed(files) if p.exists()]  # labels.json first
        if there and not force:
            raise ConfigError(f"OUTPUT {there[0]}: exists already (a set generated before?); "
                              f"--force replaces it, or generate into another folder")
        made = generate(output, n_grasps=grasps, seed=seed)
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
