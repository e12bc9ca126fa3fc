"""Warnings for inputs that are not what topgrasp is for: each rule compares the scene with
the pipeline's own assumptions and parameters, never with a threshold fitted to a scene.

- `crop_share`: the crop's range holds less than half of the scan's finite points: the range
  is not where most of the scene is (a scan in millimetres, a sensor farther away);
- `cropped_objects`: what the crop dropped holds a cluster, by the cluster stage's own rules
  (gap, size, height above the table), standing on the table's plane where the table goes on
  beyond the range: an object the range cut off;
- `small_table`: the table seen is smaller than the footprints of what stands on it: objects
  stand on a table, so this "table" is more likely an object's face (a scan of one object).
"""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.clusters import euclidean_clusters
from topgrasp.algorithms.columns import in_frame
from topgrasp.algorithms.support import extent, heights


def crop_share(n_finite: int, n_kept: int, where: str) -> str | None:
    """A warning when the crop kept fewer than half of the `n_finite` finite points."""
    if n_finite == 0 or 2 * n_kept >= n_finite:
        return None
    return (
        f"the crop ({where}) dropped {n_finite - n_kept} of the {n_finite} finite points "
        f"({100 * (n_finite - n_kept) / n_finite:.0f} %): most of the scan lies outside "
        f"the working range"
    )


def cropped_objects(
    beyond: np.ndarray,
    normal: np.ndarray,
    offset: float,
    *,
    tolerance: float,
    min_height: float,
    max_height: float | None,
    min_points: int,
    where: str,
) -> str | None:
    """A warning when the finite points the crop dropped (`beyond`, (M, 3)) hold a cluster
    standing on the table's plane (normal . p + offset = 0): points from min_height up to
    max_height above it, connected by gaps of at most `tolerance`, at least `min_points` of
    them, whose lowest point is within `tolerance` of the table band and with points of the
    plane itself (the table going on) within `tolerance` of that foot. The cluster stage's
    own parameters, so the rule finds what it would have taken as an object."""
    if len(beyond) == 0:
        return None
    h = heights(beyond, normal, offset)
    on_plane = beyond[np.abs(h) <= min_height]
    rise = (h > min_height) if max_height is None else (h > min_height) & (h <= max_height)
    up = np.flatnonzero(rise)
    if len(on_plane) == 0 or len(up) < min_points:
        return None
    from scipy.spatial import cKDTree

    plane_tree = cKDTree(on_plane)
    lost = []
    for g in euclidean_clusters(beyond[up], tolerance, min_points, len(up)):
        rows = up[g]
        foot = rows[h[rows] <= min_height + tolerance]
        if (
            len(foot)
            and np.isfinite(plane_tree.query(beyond[foot], distance_upper_bound=tolerance)[0]).any()
        ):
            lost.append((len(rows), float(h[rows].max())))
    if not lost:
        return None
    n, top = max(lost)
    return (
        f"the crop ({where}) dropped {len(lost)} cluster{'s' if len(lost) > 1 else ''} "
        f"standing on the table's plane beyond it (the largest {n} points, "
        f"{top:.2f} m tall): an object may be lost; widen the range to keep it"
    )


def small_table(
    points: np.ndarray, table_rows: np.ndarray, objects: list[np.ndarray], frame: np.ndarray
) -> str | None:
    """A warning when the convex hull of the table's points, seen from above, is smaller
    than the sum of the objects' footprints' convex hulls (areas in the table's plane)."""
    if not objects or len(table_rows) < 3:
        return None
    # The extents the cluster stage's on_table check uses (hulls of up to 4096 points each):
    # the whole table's hull took 190 ms on clutter.ply's 78,000 table points.
    table = extent(points, table_rows, frame).hull.area
    # A footprint's bounding box holds its hull: when the boxes fit, so do the hulls, and the
    # usual scene (a table much larger than its objects) costs no hull at all.
    boxes = sum(
        float(np.prod(np.ptp(in_frame(np.take(points, g, axis=0), frame), axis=0))) for g in objects
    )
    if boxes <= table:
        return None
    stood = sum(extent(points, g, frame).hull.area for g in objects)
    if table >= stood:
        return None
    return (
        f"the table seen ({table:.4f} m2) is smaller than the footprints of what stands "
        f"on it ({stood:.4f} m2): is there a table in this scan? (its plane may be a face "
        f"of an object)"
    )
