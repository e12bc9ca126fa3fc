"""Scoring object segmentation as the OSD literature does (UCN, UOIS-Net-3D, UOAIS-Net, ...).

Pure numpy/scipy, no I/O. The recipe (docs/segmentation-metrics.md):

1. Per scene, integer label maps over the same (original) points, 0 = background (the table
   counts as background); objects are the distinct labels > 0.
2. Pair score F[i, j] = 2 |A_i ∩ B_j| / (|A_i| + |B_j|) (Dice) for GT object i, prediction j.
3. One-to-one Hungarian matching maximising the total F (min(#GT, #pred) pairs, some maybe F=0).
4. Overlap precision P = sum_matched |A ∩ B| / points in any predicted object, recall
   R = same / points in any GT object, F = 2PR / (P + R) (0 when P + R = 0).
5. %75 = matched pairs with F > 0.75 / number of GT objects.
6. Edge cases: no prediction but GT: P=1, R=0, F=0, %75=0; prediction but no GT: P=0, R=1,
   F=0, %75=0 (as the reference implementations do); both empty: everything 1.
7. Data set: plain means over scenes of each per-scene number (F averaged, not recomputed).

Mapping a pipeline result back to the original points (`on_original_points`):
every row of `scene.cloud` carries `scene.cloud.index`, its row in the original file. Points
the pipeline dropped (non-finite, cropped, denoised, or merged by the voxel grid) are
background by default (`voxel=None`), as the doc prescribes. With `voxel` given (the
downsample stage's voxel edge, e.g. 0.003), a finite original point that is not in the cloud
takes the value of its nearest KEPT point (any kept point, labelled or not) if that point
lies within `voxel` metres, so downsampling does not change what is scored: a point merged
into an object's voxel is scored as that object. NaN points always stay background. The fill
cannot tell a voxel-dropped point from a cropped/denoised one: a dropped point within `voxel`
of a kept point is filled whichever stage dropped it (only at the crop boundary does it matter).
"""

from __future__ import annotations

from collections import defaultdict
from numbers import Integral, Real

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from topgrasp.errors import ConfigError, InputError

#: mOSD labels: 0 invalid, 1-9 table, >= 20 object segments (label // 10 = object)
MOSD_FIRST_OBJECT_LABEL = 20
#: a matched pair counts towards %75 when its Dice F exceeds this
F_THRESHOLD = 0.75
#: share of points that makes an object "taken" (under-) or a piece "inside" (over-segmentation)
MAJORITY = 0.5
#: boundary pixels match within this share of the image diagonal (the doc's 0.003: 3 px)
BOUNDARY_TOLERANCE = 0.003


# --------------------------------------------------------------------------- mapping back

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
        raise InputError(f"scene.cloud.index points outside the {n} original points: the "
                         f"scene was not made from them")
    source[index] = np.arange(len(index))
    if voxel is None:
        return source
    if points is None:
        raise ValueError("filling voxel-dropped points needs points_original as an (n, 3) array")
    if not voxel > 0:
        raise ConfigError(f"voxel must be > 0; got {voxel!r}")
    dropped = np.isfinite(points).all(axis=1)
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


def on_original_points(points_original, scene, voxel: float | None = None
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
    return (_take(_object_rows(scene), source, np.int64),
            _take(_table_rows(scene), source, bool))


def gt_objects(labels) -> np.ndarray:
    """(n,) int64 GT object ids from mOSD labels: labels < 20 (invalid 0, table 1-9, anything
    else below 20) -> 0; each distinct label >= 20 is its own object, id = the label itself
    (the segmentation doc's rule: the parts of one object are scored as objects)."""
    labels = np.asarray(labels).astype(np.int64)
    return np.where(labels >= MOSD_FIRST_OBJECT_LABEL, labels, 0)


def gt_physical_objects(labels) -> np.ndarray:
    """(n,) int64 ids of the things one could pick up: label // 10 for labels >= 20 (mOSD
    gives each object a decade, its parts, e.g. a tin and its lid, the labels within it),
    0 for the rest."""
    labels = np.asarray(labels).astype(np.int64)
    return np.where(labels >= MOSD_FIRST_OBJECT_LABEL, labels // 10, 0)


# --------------------------------------------------------------------------- per scene

def segmentation_scores(gt, pred) -> dict:
    """The doc's per-scene numbers for integer label maps `gt` and `pred` over the same points
    (objects = distinct labels > 0).

    Returns precision, recall, f_measure, share_f75 (%75 as a fraction), n_gt, n_pred,
    matched (list of (gt_id, pred_id, f) of the Hungarian pairs, F = 0 pairs included),
    over_segmented and under_segmented:

    * under_segmented: for each predicted object, the GT objects of which it holds >= 50 % of
      the GT object's points; a prediction taking c >= 2 GT objects adds c - 1 (merging two
      objects counts one, three counts two).
    * over_segmented: for each GT object, the predicted objects that have >= 50 % of their own
      points inside it; a GT object holding c >= 2 such pieces adds c - 1 (splitting one object
      in two counts one).
    """
    gt = np.asarray(gt).astype(np.int64).ravel()
    pred = np.asarray(pred).astype(np.int64).ravel()
    if gt.shape != pred.shape:
        raise ValueError(f"gt and pred differ in length: {gt.shape} vs {pred.shape}")
    gt_ids = np.unique(gt[gt > 0])
    pred_ids = np.unique(pred[pred > 0])
    n_gt, n_pred = len(gt_ids), len(pred_ids)
    result = {"n_gt": n_gt, "n_pred": n_pred, "matched": [],
              "over_segmented": 0, "under_segmented": 0}
    if n_gt == 0 or n_pred == 0:
        if n_gt == 0 and n_pred == 0:
            p, r, share = 1.0, 1.0, 1.0
        elif n_pred == 0:
            p, r, share = 1.0, 0.0, 0.0
        else:
            p, r, share = 0.0, 1.0, 0.0
        result.update(precision=p, recall=r, share_f75=share,
                      f_measure=1.0 if n_gt == n_pred == 0 else 0.0)
        return result

    gt_size = np.bincount(np.searchsorted(gt_ids, gt[gt > 0]), minlength=n_gt).astype(float)
    pred_size = np.bincount(np.searchsorted(pred_ids, pred[pred > 0]),
                            minlength=n_pred).astype(float)
    both = (gt > 0) & (pred > 0)
    cell = np.searchsorted(gt_ids, gt[both]) * n_pred + np.searchsorted(pred_ids, pred[both])
    inter = np.bincount(cell, minlength=n_gt * n_pred).reshape(n_gt, n_pred).astype(float)

    dice = 2.0 * inter / (gt_size[:, None] + pred_size[None, :])
    rows, cols = linear_sum_assignment(dice, maximize=True)
    true_pos = inter[rows, cols].sum()
    p = float(true_pos / pred_size.sum())
    r = float(true_pos / gt_size.sum())
    f = 2 * p * r / (p + r) if p + r > 0 else 0.0
    pair_f = dice[rows, cols]
    order = np.argsort(gt_ids[rows], kind="stable")
    taken = inter >= MAJORITY * gt_size[:, None]      # prediction j holds most of GT i
    inside = inter >= MAJORITY * pred_size[None, :]   # most of prediction j lies in GT i
    result.update(
        precision=p, recall=r, f_measure=float(f),
        share_f75=float(np.count_nonzero(pair_f > F_THRESHOLD) / n_gt),
        matched=[(int(gt_ids[rows[k]]), int(pred_ids[cols[k]]), float(pair_f[k])) for k in order],
        under_segmented=int(np.maximum(taken.sum(axis=0) - 1, 0).sum()),
        over_segmented=int(np.maximum(inside.sum(axis=1) - 1, 0).sum()),
    )
    return result


def boundary_radius(height: int, width: int) -> int:
    """The doc's boundary tolerance in pixels: ceil(0.003 x the image diagonal) (3 at 640x480)."""
    return int(np.ceil(BOUNDARY_TOLERANCE * np.hypot(height, width)))


def boundary_map(mask: np.ndarray) -> np.ndarray:
    """(H, W) bool: the pixels of a (H, W) bool mask whose right, lower or lower-right
    neighbour differs from them (the doc's rule, DAVIS's seg2bmap: boundaries one pixel wide,
    half a pixel towards the origin); on the last row only the right neighbour counts, on
    the last column the lower, and never the last pixel."""
    mask = np.asarray(mask, dtype=bool)
    right = np.zeros_like(mask)
    below = np.zeros_like(mask)
    diagonal = np.zeros_like(mask)
    right[:, :-1] = mask[:, 1:]
    below[:-1, :] = mask[1:, :]
    diagonal[:-1, :-1] = mask[1:, 1:]
    edge = (mask ^ right) | (mask ^ below) | (mask ^ diagonal)
    edge[-1, :] = mask[-1, :] ^ right[-1, :]
    edge[:, -1] = mask[:, -1] ^ below[:, -1]
    edge[-1, -1] = False
    return edge


def boundary_scores(gt_image, pred_image, matched, radius: int | None = None) -> dict:
    """The doc's boundary precision, recall and F over (H, W) integer label images, for the
    Hungarian pairs `matched` of `segmentation_scores` on the same labels (as UOIS-Net and
    UCN compute them). A matched prediction's boundary pixels within `radius` pixels (a disk;
    default `boundary_radius`) of its GT object's boundary count towards precision, over the
    boundary pixels of every predicted object; the GT's within `radius` of the prediction's,
    towards recall, over every GT object's. Edge cases as `segmentation_scores`."""
    from scipy.ndimage import binary_dilation

    gt_image, pred_image = np.asarray(gt_image), np.asarray(pred_image)
    if gt_image.ndim != 2 or gt_image.shape != pred_image.shape:
        raise ValueError(f"need two label images of one shape; got {gt_image.shape} and "
                         f"{pred_image.shape}")
    radius = boundary_radius(*gt_image.shape) if radius is None else radius
    gt_ids = np.unique(gt_image[gt_image > 0])
    pred_ids = np.unique(pred_image[pred_image > 0])
    if len(gt_ids) == 0 or len(pred_ids) == 0:
        p, r = (1.0, 1.0) if len(gt_ids) == len(pred_ids) else \
            (1.0, 0.0) if len(pred_ids) == 0 else (0.0, 1.0)
        f = 1.0 if len(gt_ids) == len(pred_ids) == 0 else 0.0
        return {"boundary_precision": p, "boundary_recall": r, "boundary_f_measure": f}
    y, x = np.mgrid[-radius:radius + 1, -radius:radius + 1]
    disk = x * x + y * y <= radius * radius
    gt_edges = {i: boundary_map(gt_image == i) for i in gt_ids}
    pred_edges = {j: boundary_map(pred_image == j) for j in pred_ids}
    precise = recalled = 0
    for gt_id, pred_id, _ in matched:
        g, q = gt_edges[gt_id], pred_edges[pred_id]
        precise += np.count_nonzero(q & binary_dilation(g, disk))
        recalled += np.count_nonzero(g & binary_dilation(q, disk))
    p = precise / max(sum(np.count_nonzero(e) for e in pred_edges.values()), 1)
    r = recalled / max(sum(np.count_nonzero(e) for e in gt_edges.values()), 1)
    return {"boundary_precision": float(p), "boundary_recall": float(r),
            "boundary_f_measure": float(2 * p * r / (p + r)) if p + r > 0 else 0.0}


def table_iou(gt_table, pred_table) -> float:
    """Intersection over union of two boolean table masks over the same points; 1.0 when both
    are empty."""
    a = np.asarray(gt_table, dtype=bool).ravel()
    b = np.asarray(pred_table, dtype=bool).ravel()
    if a.shape != b.shape:
        raise ValueError(f"masks differ in length: {a.shape} vs {b.shape}")
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else float(np.count_nonzero(a & b) / union)


# --------------------------------------------------------------------------- data set

def _is_number(value) -> bool:
    return isinstance(value, (Real, np.number)) and not isinstance(value, (str, bytes))


def _means(rows: list[dict]) -> dict:
    sums: dict[str, float] = defaultdict(float)
    counts: dict[str, int] = defaultdict(int)
    for row in rows:
        for key, value in row.items():
            if _is_number(value) and np.isfinite(value):
                sums[key] += float(value)
                counts[key] += 1
    return {key: sums[key] / counts[key] for key in sums}


def dataset_scores(rows: list[dict]) -> dict:
    """Plain means over scenes of every numeric per-scene value (precision, recall, f_measure,
    share_f75, n_gt, n_pred, over/under_segmented, table_iou, ...); F is averaged, not
    recomputed from the mean P and R. Non-numeric values (matched, names) are ignored; a key
    is averaged over the rows that carry a finite number for it.

    Returns those means plus n_scenes, and per_category: {category: {means..., n_scenes}} for
    the rows carrying a "category" key ({} when none does).
    """
    rows = list(rows)
    out = _means(rows)
    out["n_scenes"] = len(rows)
    groups: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        if row.get("category") is not None:
            groups[str(row["category"])].append(row)
    out["per_category"] = {cat: {**_means(group), "n_scenes": len(group)}
                           for cat, group in sorted(groups.items())}
    return out
