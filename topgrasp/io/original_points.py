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

from topgrasp.algorithms.columns import finite_rows
from topgrasp.errors import ConfigError, InputError


def _source_rows(points_original, scene, voxel: float | None, classes=None) -> np.ndarray:
    """(n,) int64: the row of `scene.cloud` whose value each original point takes, -1 for
    none; see the module docstring. `classes` (per row of the cloud, optional): rows of one
    class give the same values, so between equidistant kept points of one class any may be
    the source (the tree is asked only when their classes differ)."""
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
    dropped = finite_rows(points)
    dropped[index] = False
    query = np.flatnonzero(dropped)
    if len(query) == 0:
        return source
    width, height = getattr(cloud, "width", 0), getattr(cloud, "height", 1)
    grid = (width, height) if height > 1 and width * height == n else None
    nearest = _nearest_kept(points, index, query, voxel, grid, classes)
    near = nearest >= 0
    source[query[near]] = nearest[near]
    return source


def _nearest_kept(points, index, query, voxel: float, grid: tuple[int, int] | None, classes=None):
    """Per row of `query`: the row of `index` whose point is nearest to `points[query]`
    within `voxel`, -1 for none; exactly what cKDTree(points[index]).query(points[query],
    distance_upper_bound=voxel) gives, its choice between equidistant points included.

    The tree is the costly part: on an organized cloud (`grid` = (width, height)) most
    points are answered from their image neighbours instead (`_window_nearest`), and only
    the rest (ties among them) go to the tree. The tree's answer for one point does not
    depend on the others queried, so it stays the same. With `classes` (per row of `index`)
    a point equidistant from kept points of one class may get any of them."""
    nearest = np.full(len(query), -1, dtype=np.int64)
    todo = np.ones(len(query), dtype=bool)
    kept = np.take(points, index, axis=0)
    # the image's proof needs every kept point in front of the camera (finite ray slopes)
    if grid is not None and np.isfinite(kept).all() and (kept[:, 2] > 0).all():
        found, proved = _window_nearest(points, index, kept, query, voxel, *grid, classes)
        nearest[proved] = found[proved]
        todo = ~proved
    if todo.any():
        rest = np.flatnonzero(todo)
        tree = cKDTree(kept)
        dist, rows = tree.query(
            np.take(points, query[rest], axis=0), k=1, distance_upper_bound=voxel * (1 + 1e-9)
        )
        near = dist <= voxel
        nearest[rest[near]] = rows[near]
    return nearest


# Relative slack on the proof's comparisons: far above the rounding of the few operations
# each side takes, far below any gap the proof relies on.
SLACK = 1e-6


def _window_nearest(
    points, index, kept_points, query, voxel: float, width: int, height: int, classes=None
):
    """(found, proved) per row of `query` on an organized cloud (original row r is pixel
    (r % width, r // width); `points` has width x height rows; `kept_points` are
    `points[index]`, finite, z > 0): where `proved`, `found` is the row of `index` a cKDTree
    over the kept points would answer (-1: none within voxel).

    The candidates are the kept points among the 8 image neighbours, their squared distances
    summed as cKDTree sums them ((dx² + dy²) + dz²), so that equal ones stay equal. The
    proof that no kept point outside this 3 x 3 window is as near: a point q lies on the
    plane through the y axis x = s_q z (s = x / z), whose distance from a query point p with
    z_p > 0 is z_p |s_q - s_p| / sqrt(1 + s_q²). Every kept point two columns or more right
    of p has s_q >= the least slope of those columns, and p's slope is at most the largest
    of its own column, so their gap bounds the distance from below; the same holds to the
    left, and with t = y / z above and below. For a camera's cloud (rays through the
    origin) the gap is about two pixels' angle, so the bound clears the nearest neighbour.
    Not proved (left to the tree): several candidates (near-)equally near, which the tree
    breaks in its own order (unless all are of one of `classes`: then the first is taken),
    a best candidate at (nearly) exactly `voxel`, and points whose bound does not clear the
    best candidate."""
    n_pixels = width * height
    kept = np.zeros(n_pixels, dtype=bool)
    kept[index] = True
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    # NaN slopes (non-finite rows) are skipped by fmin/fmax; a query point with z <= 0 gets
    # a bound <= 0: nothing is proved there
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (x / z).reshape(height, width)
        t = (y / z).reshape(height, width)
    kept_image = kept.reshape(height, width)
    column_gap = _beyond_gap(s, kept_image)
    row_gap = _beyond_gap(t.T, kept_image.T)

    # kept points by pixel, one image row of padding before and after so that every
    # neighbour of a pixel is an entry (a neighbour across the left/right border is another
    # row's pixel: outside the window, so the proof already bounds it)
    pad = width + 1
    by_pixel = np.full((n_pixels + 2 * pad, 3), np.inf)
    by_pixel[pad + index] = kept_points
    kept_row = np.full(n_pixels + 2 * pad, -1, dtype=np.int64)
    kept_row[pad + index] = np.arange(len(index))
    offsets = np.array(
        [dv * width + du for dv in (-1, 0, 1) for du in (-1, 0, 1) if du or dv], dtype=np.int64
    )
    at = pad + query
    p = np.take(points, query, axis=0)
    d2 = np.empty((len(offsets), len(query)))
    for k, offset in enumerate(offsets):
        diff = np.take(by_pixel, at + offset, axis=0) - p
        diff *= diff
        d2[k] = diff[:, 0] + diff[:, 1] + diff[:, 2]
    # Exact ties, and what is within 1e-12 of a tie or of `voxel`, go to the tree: so no
    # answer hangs on the last bits of a sum.
    best = d2.min(axis=0)
    is_best = d2 <= best * (1 + 1e-12)
    unique = is_best.sum(axis=0) == 1
    dist = np.sqrt(best)
    within = dist <= voxel
    if classes is not None:
        # equidistant candidates of one class: whichever the tree took, the values are the same
        tied = np.flatnonzero(~unique & within)
        among = is_best[:, tied]
        of = classes[kept_row[pad + query[tied] + offsets[:, None]]]  # -1 rows: masked out
        lowest = np.where(among, of, np.iinfo(np.int64).max).min(axis=0)
        highest = np.where(among, of, np.iinfo(np.int64).min).max(axis=0)
        one_class = tied[lowest == highest]
        is_best[:, one_class] &= np.cumsum(is_best[:, one_class], axis=0) == 1  # the first
        unique[one_class] = True
    which = np.where(unique, (is_best * np.arange(len(offsets))[:, None]).sum(axis=0), 0)
    clear = np.abs(dist - voxel) > voxel * 1e-12
    found = np.where(within, kept_row[at + offsets[which]], -1)
    with np.errstate(invalid="ignore"):
        bound = p[:, 2] * np.minimum(column_gap[query % width], row_gap[query // width])
    proved = (unique | ~within) & clear & (bound > np.minimum(dist, voxel) * (1 + SLACK))
    return found, proved


def _beyond_gap(slope, kept) -> np.ndarray:
    """Per image column of (H, W) ray slopes (pass the transposes for rows): a lower bound,
    per metre of the query point's z, on the distance from any point in the column to a kept
    point two or more columns away (inf where there is none; <= 0 where there is no bound).
    The kept points' slopes must be finite. See `_window_nearest`."""
    own_max = np.fmax.reduce(slope, axis=0)  # every point's, a superset of the queries'
    own_min = np.fmin.reduce(slope, axis=0)
    kept_min = np.where(kept, slope, np.inf).min(axis=0)
    kept_max = np.where(kept, slope, -np.inf).max(axis=0)
    after = np.minimum.accumulate(kept_min[::-1])[::-1]  # least slope from here on
    before = np.maximum.accumulate(kept_max)  # largest slope up to here
    none = np.full(2, np.inf)
    with np.errstate(invalid="ignore"):  # inf - inf: no point on either side
        gap = np.minimum(
            np.concatenate([after[2:], none]) - own_max,
            own_min - np.concatenate([-none, before[:-2]]),
        )
    lines = np.isfinite(kept_min)  # the columns with kept points, not their +-inf
    steepest = np.abs(np.concatenate([kept_min[lines], kept_max[lines]])).max(initial=0.0)
    return gap / np.sqrt(1 + steepest * steepest)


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
    objects, table = _object_rows(scene), _table_rows(scene)
    classes = None if objects is None or table is None else objects * 2 + table
    source = _source_rows(points_original, scene, voxel, classes)
    return _take(objects, source, np.int64), _take(table, source, bool)
