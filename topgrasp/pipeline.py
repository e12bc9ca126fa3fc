"""Running stages: checks what each needs before any point is read, times each one."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from topgrasp.config import PipelineConfig, from_mapping
from topgrasp.errors import InputError, StageError
from topgrasp.io.results import decode_rows, plane_from, rows_count, source_from
from topgrasp.io.scene_file import raw_scene
from topgrasp.model import Cloud, ObjectCluster, Scene, StageRun
from topgrasp.parallel import keep_freed_memory, one_blas_thread
from topgrasp.registry import STAGES, provided, providers

# The whole pipeline, in order; `write` runs only when there is somewhere to write to.
PIPELINE = tuple(name for name in STAGES if name != "write")


def stages_through(name: str) -> tuple[str, ...]:
    """The pipeline's stages up to and including `name`."""
    return PIPELINE[: PIPELINE.index(name) + 1]


def stages_before(name: str) -> tuple[str, ...]:
    """The pipeline's stages before `name`."""
    return PIPELINE[: PIPELINE.index(name)]


def stages_after(name: str, before: str | None = None) -> tuple[str, ...]:
    """The pipeline's stages after `name` (and before `before`, when given)."""
    end = len(PIPELINE) if before is None else PIPELINE.index(before)
    return PIPELINE[PIPELINE.index(name) + 1 : end]


@dataclass(frozen=True)
class Context:
    """What every stage may read besides the scene: the config and where outputs go."""

    config: PipelineConfig
    output: Path | None = None

    @property
    def seed(self) -> int:
        return self.config.seed


def check_order(names, already=()) -> None:
    """StageError unless the stages run in pipeline order after `already`, each one's needs met.

    Re-running a stage, or running one out of order, would leave later results stale (point
    rows, outlines or metrics that no longer match), so it is refused.
    """
    order = list(STAGES)
    have = set(provided(already))
    done = list(already)
    for name in names:
        later = [s for s in done if order.index(s) >= order.index(name)]
        if later:
            last = max(later, key=order.index)
            after = "" if last == name else f", which comes after '{name}'"
            raise StageError(
                name,
                f"the scene has been through '{last}' already{after}; stages run in pipeline order",
            )
        missing = sorted(STAGES[name].requires - have)
        if missing:
            need = missing[0]
            raise StageError(
                name,
                f"needs '{need}', which stage "
                f"{' or '.join(repr(p) for p in providers(need))} provides; "
                f"run that first",
            )
        have |= STAGES[name].provides
        done.append(name)


def check_config(config: PipelineConfig, names=PIPELINE) -> None:
    """ConfigError, before any scene is read, for a file the options of stages `names` name
    that the stage could not use (the orientation model: read only once a scene has grasps,
    a bad one would otherwise fail after the whole pipeline ran, or never)."""
    for name in names:
        check = STAGES[name].check
        if check is not None:
            check(config[name], config)


def run_stage(scene: Scene, name: str, ctx: Context) -> Scene:
    """`scene` after stage `name`; a scene that already failed passes through to `write`."""
    if scene.status != "ok" and name != "write":
        return scene
    check_order([name], scene.stages_run)
    start = time.perf_counter()
    out = STAGES[name].run(scene, ctx.config[name], ctx)
    return replace(out, history=scene.history + (StageRun(name, time.perf_counter() - start),))


def run_stages(scene: Scene, names, ctx: Context) -> Scene:
    """`scene` after each stage of `names` in turn (checked first, unless it already failed)."""
    if scene.status == "ok":
        check_order(names, scene.stages_run)
    keep_freed_memory()
    with one_blas_thread():
        for name in names:
            scene = run_stage(scene, name, ctx)
    return scene


def detect(path: str | Path, config: PipelineConfig, output: Path | None = None) -> Scene:
    """The whole pipeline on one file; writes the grasps JSON and report when `output` is set."""
    names = PIPELINE + (("write",) if output is not None else ())
    return run_stages(raw_scene(path), names, Context(config, output))


def document_scene(doc: dict[str, Any], cloud: Cloud) -> tuple[Cloud, Scene]:
    """`cloud` (the file the grasps document `doc` was made from, as `read_cloud` reads it)
    with every row, in metres (the load stage's `scale` applied), and the document's scene on
    the points its config keeps of it.

    The kept cloud is a deterministic function of the file and the config, so it is rebuilt
    by running the stages before `table` again with the document's config (about 30 ms on a
    640x480 scan; storing every kept row would more than double the document). The table is
    the kept points within the table stage's distance_threshold of the document's plane (its
    RANSAC inliers are not stored). Raises InputError when the document's objects are not
    points the document's config keeps of this cloud (another cloud, or a document of
    another topgrasp version).
    """
    config = from_mapping(doc["config"], "the document's config")
    cloud = cloud.filled()  # the document names points by original row
    if config["load"].scale != 1.0:
        cloud = replace(cloud, points=cloud.points * config["load"].scale)
    return cloud, _kept_scene(doc, cloud, config)


def _kept_scene(doc: dict[str, Any], cloud: Cloud, config: PipelineConfig) -> Scene:
    """The scene of the document on the points the pipeline kept of `cloud` (points in
    metres): its objects (from their rows) and its table (the kept points near its plane)."""
    loaded = Scene(source=source_from(doc), cloud=cloud, history=(StageRun("load", 0.0),))
    ran = run_stages(loaded, stages_after("load", before="table"), Context(config))
    kept = ran.cloud
    assert kept is not None  # the stages before the table leave a cloud, empty or not
    where = doc["input"]["path"]
    if len(kept) != doc["n_points"]:
        raise InputError(
            f"{where}: the document's config keeps {len(kept)} of its points, the "
            f"document says {doc['n_points']} (made by another topgrasp version?)"
        )
    # Objects are disjoint sets of kept points: counted before any is decoded, so that a
    # document repeating an object (or claiming more rows than the file has) costs nothing.
    try:
        sizes = [rows_count(d["rows"], len(cloud)) for d in doc["objects"]]
    except ValueError as e:
        raise InputError(f"{where}: an object's {e}") from None
    if sum(sizes) > len(kept):
        raise InputError(
            f"{where}: the document's objects hold {sum(sizes)} points, more than "
            f"the {len(kept)} its config keeps"
        )
    objects = []
    for d in doc["objects"]:
        rows = decode_rows(d["rows"], len(cloud))
        at = np.minimum(np.searchsorted(kept.index, rows), max(len(kept) - 1, 0))
        if len(kept) == 0 or not np.array_equal(kept.index[at], rows):
            raise InputError(
                f"{where}: object {d['id']}'s rows are not points the document's "
                f"config keeps (made by another topgrasp version?)"
            )
        objects.append(ObjectCluster(id=d["id"], index=at, status=d["status"]))
    table = None
    if doc["table"] is not None:
        try:
            plane = plane_from(doc["table"], np.zeros(0, np.int64))
        except ValueError as e:
            raise InputError(f"{where}: {e}") from None
        near = np.abs(plane.height(kept.points)) <= config["table"].distance_threshold
        table = replace(plane, inliers=np.flatnonzero(near))
    return Scene(
        source=loaded.source,
        cloud=kept,
        table=table,
        objects=tuple(objects),
        status=doc["status"],
        voxel_size=ran.voxel_size,
    )
