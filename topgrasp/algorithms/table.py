"""The table: the plane the objects stand on (RANSAC), its normal towards the sensor.

The largest plane is not always the table (a floor around it, a book or a board on it,
furniture beside it, no plane at all): the table is chosen among the planes level with the
largest one, as algorithms/support.py explains.
"""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.columns import column_mean, in_frame
from topgrasp.algorithms.planes import PlaneFit, fit_plane, least_squares, plane_frame
from topgrasp.algorithms.support import (
    BEHIND_SHARE,
    behind_share,
    connected,
    extent,
    floors,
    heights,
    level_planes,
    standing_points,
)
from topgrasp.model import Failed, Plane

SENSOR = np.zeros(3)  # clouds are in the sensor's frame: it sits at the origin


def find_table(
    points: np.ndarray,
    *,
    distance_threshold: float,
    iterations: int,
    min_fraction: float,
    planes: int,
    seed: int,
) -> Plane | Failed:
    """The table among (N, 3) `points`, its inliers rows of them, or a Failed saying why
    there is none. The options are the table stage's (its Config documents them); `seed`
    seeds RANSAC."""
    fit = fit_plane(points, distance_threshold, iterations, seed, towards=SENSOR)
    if not fit:
        return Failed(fit.reason)
    enough = int(np.ceil(min_fraction * len(points)))
    if len(fit.inliers) < enough:
        share = len(fit.inliers) / len(points)
        return Failed(
            f"the largest plane holds {share:.1%} of the points, less than "
            f"min_fraction {min_fraction:g}"
        )
    if planes > 1:
        candidates = [
            p
            for p in level_planes(points, fit, distance_threshold, enough, planes)
            if behind_share(points, p, distance_threshold) <= BEHIND_SHARE
        ]
        if not candidates:
            share = behind_share(points, fit, distance_threshold)
            return Failed(
                f"no surface in view (the largest plane has {share:.0%} as many "
                f"points just behind it as on it)"
            )
        candidates = [p for p, floor in zip(candidates, floors(candidates)) if not floor]
        frames = [_frame(points, p) for p in candidates]
        best = (
            0
            if len(candidates) == 1
            else max(
                range(len(candidates)),
                key=lambda k: (
                    standing_points(
                        points, candidates[k], extent(points, candidates[k].inliers, frames[k])
                    ),
                    len(candidates[k].inliers),
                ),
            )
        )
        fit = _one_surface(points, candidates[best], frames[best], distance_threshold)
    return Plane(fit.normal, fit.offset, _frame(points, fit), fit.inliers)


def _one_surface(points, fit, frame, threshold) -> PlaneFit:
    """The plane through the largest connected part of `fit`'s inliers, and its inliers in
    that part: a plane that leaned between the table and another surface as high within its
    RANSAC distance (a cabinet's top beyond the table's edge) settles on the table."""
    xy = in_frame(points, frame)  # once for both parts
    rows = connected(fit.inliers, xy)
    normal, offset = least_squares(np.take(points, rows, axis=0), fit.normal)
    inliers = np.flatnonzero(np.abs(heights(points, normal, offset)) <= threshold)
    return PlaneFit(normal, offset, connected(inliers, xy))


def _frame(points, fit):
    """The plane's frame: origin at its inliers' centre, x along the sensor's x."""
    centre = column_mean(np.take(points, fit.inliers, axis=0))
    origin = centre - (centre @ fit.normal + fit.offset) * fit.normal
    return plane_frame(fit.normal, origin, x_hint=np.array([1.0, 0.0, 0.0]))
