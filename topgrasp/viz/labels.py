"""Which object, or the table, each point of the original file belongs to.

A grasps document lists each object's kept points as rows of the file (`rows`);
io/original_points.py carries a scene's objects and table to every finite point of the
file, so a picture shows what evaluation scores: a point the voxel grid dropped takes the
value of its nearest kept point within one voxel. The scene comes from the caller
(pipeline.document_scene rebuilds it from a document).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topgrasp.io.original_points import on_original_points
from topgrasp.model import Cloud, Scene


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


def label_cloud(cloud: Cloud, scene: Scene) -> LabelledCloud:
    """Every point of `cloud` (the original file, every row, in metres) labelled with the
    objects and table of `scene` (on the points the pipeline kept of it)."""
    objects, table = on_original_points(cloud.points, scene, scene.voxel_size)
    return LabelledCloud(cloud, objects, table & (objects == 0))
