"""write: the grasps JSON and, beside it, the Markdown quality report (and graspnetAPI's array)."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from topgrasp.errors import StageError
from topgrasp.io.atomic import atomic_output, output_set
from topgrasp.io.graspnet import graspnet_array
from topgrasp.io.report import markdown
from topgrasp.io.results import scene_document
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    report: bool = option(
        True,
        "also write the Markdown quality report beside the grasps "
        "JSON, .md for .json (scene.grasps.md)",
    )
    graspnet: bool = option(
        False,
        "also write graspnetAPI's grasp array beside it, "
        ".graspnet.npy for .json (scene.grasps.graspnet.npy; "
        "detect --format graspnet)",
    )


def run(scene, cfg: Config, ctx):
    if ctx.output is None:
        raise StageError("write", "no output path given")
    output = Path(ctx.output)
    start = time.perf_counter()
    doc = with_stage_time(
        scene_document(scene, ctx.config.as_dict()), "write", time.perf_counter() - start
    )
    with output_set():  # the JSON, report and array are one result: replaced together
        with atomic_output(output) as tmp:
            tmp.write_text(grasps_json(doc))
        if cfg.report:
            with atomic_output(report_path(output)) as tmp:
                tmp.write_text(markdown(doc))
        if cfg.graspnet:
            with atomic_output(graspnet_path(output)) as tmp:
                with open(tmp, "wb") as f:  # a file object: np.save would add ".npy" to a path
                    np.save(f, graspnet_array(doc))
    return scene


def with_stage_time(doc: dict, stage: str, seconds: float) -> dict:
    """`doc` with `stage` timed too. The write stage's own entry counts building the
    document: what follows, turning it into text and files, cannot be timed in the file it
    writes (`detect -v` prints the whole stage)."""
    return {
        **doc,
        "timings": doc["timings"] + [{"stage": stage, "seconds": seconds}],
        "total_seconds": doc["total_seconds"] + seconds,
    }


def grasps_json(doc: dict) -> str:
    """The text of a grasps JSON (a file, or `detect -o -`'s stdout)."""
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"


def output_paths(output: Path, cfg: Config) -> list[Path]:
    """Every file the stage writes for `output`, the grasps JSON first."""
    return (
        [output]
        + ([report_path(output)] if cfg.report else [])
        + ([graspnet_path(output)] if cfg.graspnet else [])
    )


def report_path(output: Path) -> Path:
    return output.with_suffix(".md")


def graspnet_path(output: Path) -> Path:
    return output.with_suffix(".graspnet.npy")
