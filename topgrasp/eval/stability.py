"""How far each object's top grasp moves when the same scan is measured again.

A robot that re-plans every frame sees the same scene with fresh sensor noise each time; a
grasp choice that jumps between equivalent grasps makes it chase a different grasp every
frame. The check (`topgrasp eval --noise-seeds K --noise-sigma S`):

1. add Gaussian noise of `sigma` metres to every point along its ray from the sensor (the
   cloud is in the sensor's frame, the sensor at the origin: depth noise), once per seed
   1 .. K (numpy's default_rng(seed), so every run draws the same noise);
2. run the pipeline on each noisy copy;
3. match each object of the noise-free run to its counterpart in each noisy run by the
   original rows they share: both runs' objects on every original point (a point the voxel
   grid dropped takes its nearest kept point's, as the segmentation scores do), paired
   one-to-one by Dice (Hungarian, as the segmentation scores pair objects); a pair with Dice
   below MIN_DICE is no counterpart;
4. per object of the noise-free run that has a grasp and per seed: how far the top grasp
   (rank 1) moved, its centre in millimetres and its closing axis in degrees, sign-free (a
   parallel-jaw grasp closing along v or -v is the same grasp). It is stable when it moved
   at most STABLE_MM and STABLE_DEG; an object whose counterpart has no grasp, or that has
   no counterpart, has moved (`lost`).

Pure functions: clouds, scenes and a callable that runs the pipeline in; numbers out.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import replace
from typing import Any

import numpy as np

from topgrasp.errors import TopgraspError

STABLE_MM = 5.0  # a top grasp whose centre moved at most this far, millimetres ...
STABLE_DEG = 10.0  # ... and whose closing axis turned at most this much is stable, degrees
MIN_DICE = 0.5  # objects of two runs overlapping less are not the same object


def ray_noise(points: np.ndarray, sigma: float, seed: int) -> np.ndarray:
    """(N, 3) `points` each moved along its ray from the origin by N(0, sigma^2) metres.

    Non-finite rows stay as they are, and so does a point at the origin (it has no ray).
    The draw is one normal per row from numpy's default_rng(seed), whatever the rows hold.
    """
    points = np.asarray(points, dtype=np.float64)
    if not sigma >= 0:
        raise ValueError(f"sigma must be >= 0, got {sigma!r}")
    shift = np.random.default_rng(seed).normal(0.0, 1.0, len(points)) * sigma
    with np.errstate(invalid="ignore", divide="ignore"):
        length = np.linalg.norm(points, axis=1)
        ray = points / length[:, None]
    ok = np.isfinite(ray).all(axis=1)
    out = points.copy()
    out[ok] += shift[ok, None] * ray[ok]
    return out


def noisy_cloud(cloud, sigma: float, seed: int):
    """The Cloud with `ray_noise` on its points (fields, index and grid kept)."""
    return replace(cloud, points=ray_noise(cloud.points, sigma, seed))


def top_grasps(scene) -> list[tuple[np.ndarray, np.ndarray] | None]:
    """Per object of `scene` (in order: object k is label k + 1 of `object_labels`), its top
    grasp's centre (3,) and closing axis (3,), or None when it has none."""
    return [
        (np.asarray(o.grasps[0].center, float), np.asarray(o.grasps[0].closing, float))
        if o.grasps
        else None
        for o in scene.objects or ()
    ]


def object_labels(points_original: np.ndarray, scene, voxel: float | None) -> np.ndarray:
    """(n,) the scene's objects on every original point (0 none, object k -> k + 1); points
    the voxel grid dropped take their nearest kept point's object (`voxel`, metres)."""
    from topgrasp.io.original_points import on_original_points

    return on_original_points(points_original, scene, voxel=voxel)[0]


def displacement(
    a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]
) -> tuple[float, float]:
    """How far grasp b = (centre, closing) lies from grasp a: centre distance in millimetres
    and the angle between the closing axes in degrees, sign-free (0 to 90)."""
    moved = float(np.linalg.norm(np.asarray(b[0], float) - np.asarray(a[0], float))) * 1000.0
    ca, cb = np.asarray(a[1], float), np.asarray(b[1], float)
    cos = abs(float(ca @ cb)) / max(float(np.linalg.norm(ca) * np.linalg.norm(cb)), 1e-300)
    return moved, float(np.degrees(np.arccos(min(cos, 1.0))))


def is_stable(moved_mm: float | None, turned_deg: float | None) -> bool:
    """Within STABLE_MM and STABLE_DEG (None, a lost grasp, is not)."""
    return moved_mm is not None and moved_mm <= STABLE_MM and turned_deg <= STABLE_DEG


def movements(
    reference_labels: np.ndarray, reference_tops: list, labels: np.ndarray, tops: list
) -> dict[int, tuple[float, float] | None]:
    """For each object of the reference run that has a top grasp (key: its index k), how far
    its counterpart's top grasp lies from it, (mm, deg), or None when the counterpart has no
    grasp or there is no counterpart (Dice >= MIN_DICE on the original rows, one-to-one).

    reference_labels, labels : (n,) objects on the same original points (k -> k + 1)
    reference_tops, tops     : `top_grasps` of the two runs
    """
    from topgrasp.eval.segmentation import segmentation_scores

    counterpart = {
        gt - 1: pred - 1
        for gt, pred, f in segmentation_scores(reference_labels, labels)["matched"]
        if f >= MIN_DICE
    }
    out: dict[int, tuple[float, float] | None] = {}
    for k, top in enumerate(reference_tops):
        if top is None:
            continue
        j = counterpart.get(k)
        other = tops[j] if j is not None and j < len(tops) else None
        out[k] = None if other is None else displacement(top, other)
    return out


def scan_stability(
    moves: list[dict[int, tuple[float, float] | None]], sigma: float
) -> dict[str, Any]:
    """One scan's report from `movements` of each noisy run (one dict per seed).

    objects : per reference object with a grasp, its id (index k) and per seed moved_mm and
              turned_deg (None when lost);
    n_grasps: those objects; n_pairs = n_grasps x seeds; n_stable, n_lost; share =
              n_stable / n_pairs (1.0 when there is no pair: nothing could move);
    median_mm, median_deg over the pairs that kept a grasp (None when none did).
    """
    ids = sorted({k for m in moves for k in m})
    objects = [
        {
            "object": k,
            "moved_mm": [None if m.get(k) is None else round(m[k][0], 4) for m in moves],
            "turned_deg": [None if m.get(k) is None else round(m[k][1], 4) for m in moves],
        }
        for k in ids
    ]
    return {"sigma": float(sigma), "seeds": len(moves), **_tally(objects), "objects": objects}


def _tally(objects: Iterable[dict]) -> dict[str, Any]:
    """n_grasps, n_pairs, n_stable, n_lost, share, median_mm, median_deg of object rows."""
    objects = list(objects)
    mm = [v for o in objects for v in o["moved_mm"]]
    deg = [v for o in objects for v in o["turned_deg"]]
    kept = [(a, b) for a, b in zip(mm, deg) if a is not None]
    stable = sum(is_stable(a, b) for a, b in zip(mm, deg))
    return {
        "n_grasps": len(objects),
        "n_pairs": len(mm),
        "n_stable": int(stable),
        "n_lost": len(mm) - len(kept),
        "share": stable / len(mm) if mm else None,
        "median_mm": float(np.median([a for a, _ in kept])) if kept else None,
        "median_deg": float(np.median([b for _, b in kept])) if kept else None,
    }


def summary(rows: list[dict[str, Any]], sigma: float, seeds: int) -> dict[str, Any]:
    """The data set's stability from report rows carrying `stability`: every scan's pairs
    pooled (share = stable pairs / all pairs, medians over all kept pairs), overall and per
    category (the rows' `category`), with the scan counts."""
    rows = [r for r in rows if "stability" in r]

    def pooled(group):
        return {
            **_tally(o for r in group for o in r["stability"]["objects"]),
            "n_scans": len(group),
        }

    categories: dict[str, list] = {}
    for r in rows:
        categories.setdefault(r["category"], []).append(r)
    return {
        "sigma": float(sigma),
        "seeds": int(seeds),
        **pooled(rows),
        "per_category": {name: pooled(group) for name, group in sorted(categories.items())},
    }


def noise_stability(
    loaded, reference, run: Callable, sigma: float, seeds: int, voxel: float | None
) -> dict[str, Any]:
    """The stability report of one scan.

    loaded    : the load stage's scene (its cloud in the sensor frame, metres)
    reference : the pipeline's result on it, noise-free
    run       : noisy loaded scene -> the pipeline's result on it
    seeds     : noisy copies, seeds 1 .. seeds; voxel : the downsample stage's edge or None
    """
    original = loaded.cloud.filled()
    reference_labels = object_labels(original.points, reference, voxel)
    reference_tops = top_grasps(reference)
    moves = []
    for seed in range(1, seeds + 1):
        noisy = replace(loaded, cloud=noisy_cloud(loaded.cloud, sigma, seed))
        try:
            result = run(noisy)
        except TopgraspError:  # a copy the pipeline cannot process has lost every grasp
            moves.append({k: None for k, top in enumerate(reference_tops) if top is not None})
            continue
        labels = object_labels(noisy.cloud.filled().points, result, voxel)
        moves.append(movements(reference_labels, reference_tops, labels, top_grasps(result)))
    return scan_stability(moves, sigma)
