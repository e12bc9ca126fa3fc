"""The values that flow between stages.

All are frozen: a stage returns a new Scene (`dataclasses.replace`) and never mutates its
input. Arrays are numpy; point rows always refer to `Scene.cloud`, and `Cloud.index` maps
each row back to the point's position in the original file, so every result can be scored
against the points the user gave.

Frames: "input" is the frame of the file (for a camera, its optical frame). A 4x4 `frame`
matrix maps local coordinates to the input frame (columns: x axis, y axis, z axis, origin).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Failed:
    """A falsy result of an estimation that did not succeed, with the reason."""

    reason: str

    def __bool__(self) -> bool:
        return False


@dataclass(frozen=True, eq=False)
class Cloud:
    """A point cloud with its per-point fields.

    points : (N, 3) float64, metres, input frame; NaN rows only before the crop stage
    index  : (N,) int64, row of each point in the original file
    colors : (N, 3) uint8 or None
    labels : (N,) int64 or None, the file's per-point `label` field (ground truth)
    width, height : the original file's grid; height > 1 means it was organized
    """

    points: np.ndarray
    index: np.ndarray
    colors: np.ndarray | None = None
    labels: np.ndarray | None = None
    width: int = 0
    height: int = 1

    def __len__(self) -> int:
        return len(self.points)

    @property
    def organized(self) -> bool:
        return self.height > 1

    def take(self, rows: np.ndarray) -> Cloud:
        """The subset at `rows` (indices or boolean mask), original indices carried along."""
        rows = np.asarray(rows)
        if rows.dtype == bool:
            rows = np.flatnonzero(rows)

        def pick(a):
            # np.take, not fancy indexing: on (N, 3) arrays it is about four times faster
            return None if a is None else np.take(a, rows, axis=0)

        return replace(
            self,
            points=pick(self.points),
            index=pick(self.index),
            colors=pick(self.colors),
            labels=pick(self.labels),
        )

    def filled(self) -> Cloud:
        """One point per row of the original (index 0 .. n-1; n = width x height, or more).

        A file may list only some rows (an `index` column: a grid with its NaN points left
        out); the others become NaN points, black, label 0. Results name points by original
        row, so scoring and pictures read a scan this way.
        """
        n = max(self.width * self.height, len(self), int(self.index.max()) + 1 if len(self) else 0)
        if len(self) == n and np.array_equal(self.index, np.arange(n)):
            return self

        def spread(a, fill):
            if a is None:
                return None
            out = np.full((n,) + a.shape[1:], fill, dtype=a.dtype)
            out[self.index] = a
            return out

        return replace(
            self,
            points=spread(self.points, np.nan),
            index=np.arange(n, dtype=np.int64),
            colors=spread(self.colors, 0),
            labels=spread(self.labels, 0),
        )


@dataclass(frozen=True)
class Source:
    """Where the scene came from."""

    path: str
    sha256: str = ""
    format: str = ""
    n_points: int = 0
    width: int = 0
    height: int = 1
    fields: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Plane:
    """A plane n . p + d = 0 with n a unit vector, and the frame it defines.

    normal : (3,) unit; for the table it points towards the sensor (the input origin)
    offset : d
    frame  : (4, 4) local -> input; local z = normal, origin on the plane
    inliers: (K,) int64 rows into Scene.cloud
    """

    normal: np.ndarray
    offset: float
    frame: np.ndarray
    inliers: np.ndarray

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of (N, 3) points along the normal."""
        return points @ self.normal + self.offset


@dataclass(frozen=True, eq=False)
class TopSurface:
    """The top face of one object, flattened into its own plane.

    plane    : the top plane (normal oriented like the table's), inliers = rows of the band
    points2d : (K, 2) float64, the band's points projected into plane.frame (x, y)
    centroid2d : (2,) mean of points2d (the seed's "centre of mass")
    height   : metres of the top plane above the table, at the centroid
    outline  : shapely Polygon in plane.frame (x, y), holes kept; None until the hull stage
    """

    plane: Plane
    points2d: np.ndarray
    centroid2d: np.ndarray
    height: float
    outline: Any = None


@dataclass(frozen=True, eq=False)
class Grasp:
    """A two-finger grasp on a top surface.

    method  : how it was found: "seed" (the report's), "antipodal", "principal_axis", "rim"
    contacts2d, normals2d : (2, 2) in the top frame; normals are the outline's outward normals
    contacts, normals     : (2, 3) in the input frame
    center  : (3,) midpoint of the contacts, input frame
    width   : metres between the contacts
    opening : metres the fingers open before closing: `width`, or wider where the object
              widens below its contacts (algorithms/collision.py's opening_past_itself)
    approach: (3,) unit, the direction the hand moves in (down the table normal)
    closing : (3,) unit, from contact 0 to contact 1
    pose    : (4, 4) gripper -> input; columns approach, closing, approach x closing, center
    depth   : metres the fingertips reach below the contacts, along the approach
    score   : the selection score in [0, 1] (algorithms/selection.py)
    metrics : name -> value, filled by the quality stage
    learned : what a trained model predicts here (the orientation stage), or None
    """

    method: str
    contacts2d: np.ndarray
    normals2d: np.ndarray
    contacts: np.ndarray
    normals: np.ndarray
    center: np.ndarray
    width: float
    approach: np.ndarray
    closing: np.ndarray
    pose: np.ndarray
    depth: float = 0.0
    opening: float = 0.0
    score: float = 0.0
    metrics: dict[str, float | None] = field(default_factory=dict)
    learned: dict[str, Any] | None = None


@dataclass(frozen=True, eq=False)
class ObjectCluster:
    """One object standing on the table.

    index : (M,) int64 rows into Scene.cloud, sorted
    status: "ok", or why a later stage could not go on with this object
    """

    id: int
    index: np.ndarray
    status: str = "ok"
    top: TopSurface | None = None
    grasps: tuple[Grasp, ...] = ()


@dataclass(frozen=True, eq=False)
class Excluded:
    """A cluster above the table that is no object standing on it (a robot's arm, furniture
    beyond the table's edge), and why.

    index : (M,) int64 rows into Scene.cloud, sorted
    """

    index: np.ndarray
    reason: str


@dataclass(frozen=True)
class StageRun:
    """One stage that has run on the scene, and how long it took."""

    name: str
    seconds: float


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything known about one input, growing stage by stage.

    status : "ok", or why the pipeline could not find grasps (e.g. "no_table: ...")
    excluded : the clusters above the table the cluster stage did not take as objects
    warnings : one line each, where the input does not look like what topgrasp is for
        (algorithms/diagnostics.py); the run goes on
    beyond : (M, 3) the finite points the crop dropped, for the cluster stage's warning
        about objects the range cut off; in memory only (stage files do not carry it)
    voxel_size : the downsample stage's voxel edge (metres), None when no voxel grid thinned
        the cloud: how far a dropped point may lie from the kept point that stands for it
        (mapping results back to every original point)
    """

    source: Source
    cloud: Cloud | None = None
    table: Plane | None = None
    objects: tuple[ObjectCluster, ...] | None = None
    excluded: tuple[Excluded, ...] = ()
    status: str = "ok"
    history: tuple[StageRun, ...] = ()
    warnings: tuple[str, ...] = ()
    beyond: np.ndarray | None = None
    voxel_size: float | None = None

    @property
    def stages_run(self) -> tuple[str, ...]:
        return tuple(run.name for run in self.history)
