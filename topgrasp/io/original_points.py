"""A pipeline result on every point of the original file (`on_original_points`).

Every row of `scene.cloud` carries `scene.cloud.index`, its row in the original file. Points
the pipeline dropped (non-finite, cropped, denoised, or merged by the voxel grid) are
background by default (`voxel=None`), as docs/segmentation-metrics.md prescribes. With
`voxel` given (the downsample stage's voxel edge, e.g. 0.003), a finite original point that
is not in the cloud takes the value of its nearest KEPT point (any kept point, labelled or
not) if that point lies within `voxel` metres, so downsampling does not change what is
scored: a point merged into an object's voxel is scored as that object. NaN points always
stay background. The fill cannot tell a voxel-dropped point from a cropped/denoised one: a
dropped point within `voxel` of a kept point is filled whichever stage dropped it (only at
the crop boundary does it matter).
"""

from __future__ import annotations

from numbers import Integral

import numpy as np
from scipy.spatial import cKDTree

from topgrasp.errors import ConfigError, InputError


def _source_rows(points_original, scene, voxel: float | None) -> np.ndarray:
    """(n,) int64: the row of `scene.cloud` whose value each original point takes, -1 for
    none; see the module docstring."""
    if isinstance(points_original, Integral):
        n = int(points_original)
        points = None
    else:
        points = np.asarray(points_original, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"points_original must be (n, 3); got shape {points.shape}")
        n = len(points)
    source = np.full(n, -1, dtype=np.int64)
    cloud = getattr(scene, "cloud", None)
    if cloud is None or len(cloud) == 0:
        return source
    index = np.asarray(cloud.index, dtype=np.int64)
    if len(index) and (index.min() < 0 or index.max() >= n):
        raise InputError(
            f"scene.cloud.index points outside the {n} original points: the "
            f"scene was not made from them"
        )
    source[index] = np.arange(len(index))
    if voxel is None:
        return source
    if points is None:
        raise ValueError("filling voxel-dropped points needs points_original as an (n, 3) array")
    if not voxel > 0:
        raise ConfigError(f"voxel must be > 0; got {voxel!r}")
    dropped = np.asarray(np.isfinite(points).all(axis=1))
    dropped[index] = False
    query = np.flatnonzero(dropped)
    if len(query) == 0:
        return source
    tree = cKDTree(points[index])
    dist, nearest = tree.query(points[query], k=1, distance_upper_bound=voxel * (1 + 1e-9))
    near = dist <= voxel
    source[query[near]] = nearest[near]
    return source


def _object_rows(scene) -> np.ndarray | None:
    """Per row of `scene.cloud`: k + 1 for a point of `scene.objects[k]`, 0 for none."""
    cloud = getattr(scene, "cloud", None)
    if cloud is None:
        return None
    rows = np.zeros(len(cloud), dtype=np.int64)
    for k, obj in enumerate(scene.objects or ()):
        rows[np.asarray(obj.index, dtype=np.int64)] = k + 1
    return rows


def _table_rows(scene) -> np.ndarray | None:
    """Per row of `scene.cloud`: True for the table's inliers."""
    cloud = getattr(scene, "cloud", None)
    if cloud is None:
        return None
    rows = np.zeros(len(cloud), dtype=bool)
    if scene.table is not None:
        rows[np.asarray(scene.table.inliers, dtype=np.int64)] = True
    return rows


def _take(row_values: np.ndarray | None, source: np.ndarray, dtype) -> np.ndarray:
    out = np.zeros(len(source), dtype=dtype)
    if row_values is not None:
        have = source >= 0
        out[have] = row_values[source[have]]
    return out


def on_original_points(
    points_original, scene, voxel: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The scene's objects and table on ALL original points (mapped back once for both):

    objects : (n,) int64, 0 = background/unassigned, `scene.objects[k]` -> k + 1 (via
              `scene.cloud.index[obj.index]`)
    table   : (n,) bool, the table's inliers (`scene.table.inliers`)

    points_original : (n, 3) original points (NaN rows allowed), or just n (no fill then)
    voxel : None -> points not in the cloud are 0 / False (the doc's rule). A float (metres,
        the voxel edge) -> a finite dropped point takes the value of its nearest kept point
        when that point is within `voxel` (0 / False if that point has none or is farther).
    Raises InputError when the scene's cloud indexes points that are not there (it was made
    from other points), ConfigError for a `voxel` <= 0; arrays of the wrong shape, or a count
    where the fill needs points, are a caller's bug (ValueError).
    """
    source = _source_rows(points_original, scene, voxel)
    return (_take(_object_rows(scene), source, np.int64), _take(_table_rows(scene), source, bool))
