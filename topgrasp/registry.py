"""The stages, in pipeline order: one explicit table, no import-time side effects."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass

from topgrasp.stages import (
    cluster,
    crop,
    denoise,
    downsample,
    grasp,
    hull,
    load,
    orientation,
    quality,
    table,
    top_surface,
    write,
)


@dataclass(frozen=True)
class StageInfo:
    """A stage: `run(scene, cfg, ctx) -> Scene`, its Config class and what it needs and gives.

    requires / provides name results of the scene ("cloud", "table", "objects", ...); the
    pipeline checks them before it reads a single point. `check(cfg, config)`, for a
    stage that reads files its options name, raises ConfigError for one that would fail it
    (with the whole PipelineConfig `config`, for what other stages' options must give it),
    before any scene is read (None: nothing to check). `doc` is the paragraph (or "")
    that `topgrasp stages show` and docs/stages.md add to the summary (see `_doc`).
    """

    name: str
    run: Callable
    Config: type
    requires: frozenset[str]
    provides: frozenset[str]
    summary: str
    doc: str
    check: Callable | None = None


def _info(name, module, requires, provides, summary) -> StageInfo:
    return StageInfo(
        name,
        module.run,
        module.Config,
        frozenset(requires),
        frozenset(provides),
        summary,
        _doc(module),
        getattr(module, "check", None),
    )


def _doc(module) -> str:
    """The first paragraph of the stage module's docstring after its `name: ...` title line
    (which the summary says again), on one line; "" for a docstring that is only the title.
    Read from the module, so that a stage's documentation has one place: beside its code."""
    paragraphs = [" ".join(p.split()) for p in inspect.cleandoc(module.__doc__).split("\n\n")]
    return paragraphs[1] if len(paragraphs) > 1 else ""


STAGES: dict[str, StageInfo] = {
    s.name: s
    for s in [
        _info(
            "load",
            load,
            (),
            ("cloud",),
            "read a PLY or PCD file (organized grid, NaN points, colours and labels kept)",
        ),
        _info(
            "crop",
            crop,
            ("cloud",),
            ("finite",),
            "keep points in the sensor's working range, drop non-finite points",
        ),
        _info("denoise", denoise, ("finite",), (), "statistical outlier removal (optional)"),
        _info(
            "downsample", downsample, ("finite",), (), "voxel grid keeping one real point per voxel"
        ),
        _info(
            "table", table, ("finite",), ("table",), "RANSAC table plane, normal towards the sensor"
        ),
        _info(
            "cluster",
            cluster,
            ("table",),
            ("objects",),
            "Euclidean clusters above the table, cut where touching objects meet",
        ),
        _info(
            "top_surface",
            top_surface,
            ("objects",),
            ("top_surfaces",),
            "per object: top plane, the band below it, projected into the plane",
        ),
        _info("hull", hull, ("top_surfaces",), ("outlines",), "2-D outline of each top surface"),
        _info("grasp", grasp, ("outlines",), ("grasps",), "two contacts on each outline"),
        _info(
            "quality",
            quality,
            ("grasps",),
            ("metrics",),
            "force closure, friction score, grasp-matrix metrics, epsilon",
        ),
        _info(
            "orientation",
            orientation,
            ("grasps",),
            ("learned",),
            "the closing direction a trained model predicts (optional)",
        ),
        _info("write", write, ("cloud",), (), "the grasps JSON and the Markdown quality report"),
    ]
}


def provided(stages_run) -> frozenset[str]:
    """What the stages that have run provide."""
    return frozenset().union(*(STAGES[name].provides for name in stages_run))


def providers(result: str) -> list[str]:
    return [s.name for s in STAGES.values() if result in s.provides]
