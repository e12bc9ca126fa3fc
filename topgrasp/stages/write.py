"""write: the grasps JSON and, beside it, the Markdown quality report."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from topgrasp.errors import StageError
from topgrasp.io.atomic import atomic_output
from topgrasp.io.report import markdown
from topgrasp.io.results import scene_document
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    report: bool = option(True, "also write the Markdown quality report (<output>.md)")


def run(scene, cfg: Config, ctx):
    if ctx.output is None:
        raise StageError("write", "no output path given")
    write_outputs(Path(ctx.output), scene_document(scene, ctx.config.as_dict()), cfg.report)
    return scene


def report_path(output: Path) -> Path:
    return output.with_suffix(".md")


def write_outputs(output: Path, doc, report: bool) -> None:
    with atomic_output(output) as tmp:
        tmp.write_text(json.dumps(doc, indent=1) + "\n")
    if report:
        with atomic_output(report_path(output)) as tmp:
            tmp.write_text(markdown(doc))
