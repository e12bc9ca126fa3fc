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

Mapping a pipeline result back to the original points: io/original_points.py.
"""

from __future__ import annotations

from collections import defaultdict
from numbers import Real

import numpy as np
from scipy.optimize import linear_sum_assignment

#: mOSD labels: 0 invalid, 1-9 table, >= 20 object segments (label // 10 = object)
MOSD_FIRST_OBJECT_LABEL = 20
#: a matched pair counts towards %75 when its Dice F exceeds this
F_THRESHOLD = 0.75
#: share of points that makes an object "taken" (under-) or a piece "inside" (over-segmentation)
MAJORITY = 0.5
#: boundary pixels match within this share of the image diagonal (the doc's 0.003: 3 px)
BOUNDARY_TOLERANCE = 0.003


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
    result = {
        "n_gt": n_gt,
        "n_pred": n_pred,
        "matched": [],
        "over_segmented": 0,
        "under_segmented": 0,
    }
    if n_gt == 0 or n_pred == 0:
        if n_gt == 0 and n_pred == 0:
            p, r, share = 1.0, 1.0, 1.0
        elif n_pred == 0:
            p, r, share = 1.0, 0.0, 0.0
        else:
            p, r, share = 0.0, 1.0, 0.0
        result.update(
            precision=p, recall=r, share_f75=share, f_measure=1.0 if n_gt == n_pred == 0 else 0.0
        )
        return result

    gt_size = np.bincount(np.searchsorted(gt_ids, gt[gt > 0]), minlength=n_gt).astype(float)
    pred_size = np.bincount(np.searchsorted(pred_ids, pred[pred > 0]), minlength=n_pred).astype(
        float
    )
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
    taken = inter >= MAJORITY * gt_size[:, None]  # prediction j holds most of GT i
    inside = inter >= MAJORITY * pred_size[None, :]  # most of prediction j lies in GT i
    result.update(
        precision=p,
        recall=r,
        f_measure=float(f),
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
    gt_image, pred_image = np.asarray(gt_image), np.asarray(pred_image)
    if gt_image.ndim != 2 or gt_image.shape != pred_image.shape:
        raise ValueError(
            f"need two label images of one shape; got {gt_image.shape} and {pred_image.shape}"
        )
    radius = boundary_radius(*gt_image.shape) if radius is None else radius
    gt_ids = np.unique(gt_image[gt_image > 0])
    pred_ids = np.unique(pred_image[pred_image > 0])
    if len(gt_ids) == 0 or len(pred_ids) == 0:
        p, r = (
            (1.0, 1.0)
            if len(gt_ids) == len(pred_ids)
            else (1.0, 0.0)
            if len(pred_ids) == 0
            else (0.0, 1.0)
        )
        f = 1.0 if len(gt_ids) == len(pred_ids) == 0 else 0.0
        return {"boundary_precision": p, "boundary_recall": r, "boundary_f_measure": f}
    y, x = np.mgrid[-radius : radius + 1, -radius : radius + 1]
    disk = x * x + y * y <= radius * radius
    gt_edges = _edges_near(gt_image, gt_ids)
    pred_edges = _edges_near(pred_image, pred_ids)
    precise = recalled = 0
    for gt_id, pred_id, _ in matched:
        g, q = gt_edges[gt_id], pred_edges[pred_id]
        precise += _within(q, g, disk, gt_image.shape)
        recalled += _within(g, q, disk, gt_image.shape)
    p = precise / max(sum(np.count_nonzero(e[2]) for e in pred_edges.values()), 1)
    r = recalled / max(sum(np.count_nonzero(e[2]) for e in gt_edges.values()), 1)
    return {
        "boundary_precision": float(p),
        "boundary_recall": float(r),
        "boundary_f_measure": float(2 * p * r / (p + r)) if p + r > 0 else 0.0,
    }


# An object's boundary map, only where it can be non-zero: (first row, first column, map).
# Whole-image maps and dilations cost 60 ms a 640x480 scan, most of eval's scoring time.
Edges = tuple[int, int, np.ndarray]


def _edges_near(image: np.ndarray, ids: np.ndarray) -> dict[int, Edges]:
    """`boundary_map(image == i)` for each id, on its bounding box grown by one pixel up and
    left (a pixel before the object's first row or column can be a boundary pixel) and down
    and right (so that the crop's own last row and column, where boundary_map's rule changes,
    hold no object pixel and are no boundary, as in the whole image)."""
    from scipy.ndimage import find_objects

    height, width = image.shape
    boxes = find_objects(np.where(image > 0, image, 0), max_label=int(ids.max()))
    edges = {}
    for i in ids:
        rows, cols = boxes[i - 1]
        r0, c0 = max(rows.start - 1, 0), max(cols.start - 1, 0)
        r1, c1 = min(rows.stop + 1, height), min(cols.stop + 1, width)
        edges[i] = (r0, c0, boundary_map(image[r0:r1, c0:c1] == i))
    return edges


def _within(a: Edges, b: Edges, disk: np.ndarray, shape) -> int:
    """How many boundary pixels of `a` lie within `disk` of one of `b`'s: the count of
    `a & binary_dilation(b, disk)` on the whole image, computed on b's box grown by the
    disk's radius (the dilation reaches no further; outside the image it is empty, as
    binary_dilation's border is)."""
    from scipy.ndimage import binary_dilation

    radius = disk.shape[0] // 2
    (ar, ac, am), (br, bc, bm) = a, b
    r0, c0 = max(br - radius, 0), max(bc - radius, 0)
    r1 = min(br + bm.shape[0] + radius, shape[0])
    c1 = min(bc + bm.shape[1] + radius, shape[1])
    window = np.zeros((r1 - r0, c1 - c0), dtype=bool)
    window[br - r0 : br - r0 + bm.shape[0], bc - c0 : bc - c0 + bm.shape[1]] = bm
    grown = binary_dilation(window, disk)
    # a's map where it overlaps the window
    top, left = max(ar, r0), max(ac, c0)
    bottom, right = min(ar + am.shape[0], r1), min(ac + am.shape[1], c1)
    if bottom <= top or right <= left:
        return 0
    return int(
        np.count_nonzero(
            am[top - ar : bottom - ar, left - ac : right - ac]
            & grown[top - r0 : bottom - r0, left - c0 : right - c0]
        )
    )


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
    out["per_category"] = {
        cat: {**_means(group), "n_scenes": len(group)} for cat, group in sorted(groups.items())
    }
    return out
