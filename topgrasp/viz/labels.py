"""Which object, or the table, each point of the original file belongs to, from its document.

A grasps document lists each object's kept points as rows of the file (`rows`). The eval
module's mapping (`on_original_points`) carries those to every finite point of
the file, so a picture shows what evaluation scores: a point the voxel grid dropped takes the
value of its nearest kept point within one voxel. That nearest kept point may be the table's
or nobody's, which the document does not list; the kept cloud, though, is a deterministic
function of the file and the config, so it is rebuilt here by running the stages before
`table` again with the document's config (about 30 ms on a 640x480 scan; storing every kept
row would more than double the document). The table is the kept points within the table
stage's distance_threshold of the document's plane (its RANSAC inliers are not stored).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from topgrasp.errors import InputError
from topgrasp.model import Cloud, ObjectCluster, Scene, StageRun


@dataclass(frozen=True, eq=False)
class LabelledCloud:
    """The original file's points and what each one is.

    cloud   : the cloud as `read_cloud` reads it (grid, colours), its points in metres (the
              load stage's `scale` applied), as every coordinate of the document is
    objects : (N,) int64, k + 1 for a point of the document's k-th object, 0 for none
    table   : (N,) bool, a point of the table (never one of an object's)
    """

    cloud: Cloud
    objects: np.ndarray
    table: np.ndarray


def label_cloud(doc: dict[str, Any], cloud: Cloud) -> LabelledCloud:
    """Every point of `cloud` (the file the document was made from, as read) labelled.

    Raises InputError when the document's objects are not points the document's config
    keeps of this cloud (another cloud, or a document of another topgrasp version).
    """
    from topgrasp.config import from_mapping
    from topgrasp.eval.segmentation import on_original_points

    config = from_mapping(doc["config"], "the document's config")
    cloud = cloud.filled()  # the document names points by original row
    if config["load"].scale != 1.0:
        cloud = replace(cloud, points=cloud.points * config["load"].scale)
    scene = kept_scene(doc, cloud, config)
    down = config["downsample"]
    voxel = down.voxel_size if down.enabled else None
    objects, table = on_original_points(cloud.points, scene, voxel)
    return LabelledCloud(cloud, objects, table & (objects == 0))


def kept_scene(doc: dict[str, Any], cloud: Cloud, config) -> Scene:
    """The scene of the document on the points the pipeline kept of `cloud` (points in
    metres): its objects (from their rows) and its table (the kept points near its plane)."""
    from topgrasp.io.results import decode_rows, plane_from, rows_count, source_from
    from topgrasp.pipeline import PIPELINE, Context, run_stages

    loaded = Scene(source=source_from(doc), cloud=cloud, history=(StageRun("load", 0.0),))
    kept = run_stages(loaded, PIPELINE[1:PIPELINE.index("table")], Context(config)).cloud
    where = doc["input"]["path"]
    if len(kept) != doc["n_points"]:
        raise InputError(f"{where}: the document's config keeps {len(kept)} of its points, the "
                         f"document says {doc['n_points']} (made by another topgrasp version?)")
    # Objects are disjoint sets of kept points: counted before any is decoded, so that a
    # document repeating an object (or claiming more rows than the file has) costs nothing.
    try:
        sizes = [rows_count(d["rows"], len(cloud)) for d in doc["objects"]]
    except ValueError as e:
        raise InputError(f"{where}: an object's {e}") from None
    if sum(sizes) > len(kept):
        raise InputError(f"{where}: the document's objects hold {sum(sizes)} points, more than "
                         f"the {len(kept)} its config keeps")
    objects = []
    for d in doc["objects"]:
        rows = decode_rows(d["rows"], len(cloud))
        at = np.minimum(np.searchsorted(kept.index, rows), max(len(kept) - 1, 0))
        if len(kept) == 0 or not np.array_equal(kept.index[at], rows):
            raise InputError(f"{where}: object {d['id']}'s rows are not points the document's "
                             f"config keeps (made by another topgrasp version?)")
        objects.append(ObjectCluster(id=d["id"], index=at, status=d["status"]))
    table = None
    if doc["table"] is not None:
        try:
            plane = plane_from(doc["table"], np.zeros(0, np.int64))
        except ValueError as e:
            raise InputError(f"{where}: {e}") from None
        near = np.abs(plane.height(kept.points)) <= config["table"].distance_threshold
        table = replace(plane, inliers=np.flatnonzero(near))
    return Scene(source=loaded.source, cloud=kept, table=table, objects=tuple(objects),
                 status=doc["status"])
