"""table: the plane the objects stand on (RANSAC), oriented towards the sensor; it defines "up".

Real cameras look at the table obliquely, so "up" is this plane's normal, never a camera
axis. The table's points stay in the cloud (later stages check collisions against them);
the cluster stage only looks above the plane.

The largest plane is not always the table (a floor around it, a book or a board on it,
furniture beside it, no plane at all): the table is chosen among the planes level with the
largest one, as algorithms/support.py explains.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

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
from topgrasp.model import Plane
from topgrasp.options import option

SENSOR = np.zeros(3)  # clouds are in the sensor's frame: it sits at the origin


@dataclass(frozen=True)
class Config:
    distance_threshold: float = option(0.01, "RANSAC inlier distance, metres (the report: 0.01)",
                                       low=0.0, low_open=True)
    iterations: int = option(1000, "RANSAC iterations", low=1)
    min_fraction: float = option(0.05, "smallest share of the cropped points the table must hold",
                                 low=0.0, high=1.0)
    planes: int = option(4, "level planes the table is chosen from: 1 takes the largest plane "
                            "(the report); more let the plane the objects stand on win over a "
                            "floor, a book or a board on the table, or furniture", low=1)


def run(scene, cfg: Config, ctx):
    points = scene.cloud.points
    fit = fit_plane(points, cfg.distance_threshold, cfg.iterations, ctx.seed, towards=SENSOR)
    if not fit:
        return replace(scene, status=f"no_table: {fit.reason}")
    enough = int(np.ceil(cfg.min_fraction * len(points)))
    if len(fit.inliers) < enough:
        share = len(fit.inliers) / len(points)
        return replace(scene, status=f"no_table: the largest plane holds {share:.1%} of the "
                                     f"points, less than min_fraction {cfg.min_fraction:g}")
    if cfg.planes > 1:
        candidates = [p for p in level_planes(points, fit, cfg.distance_threshold, enough,
                                              cfg.planes)
                      if behind_share(points, p, cfg.distance_threshold) <= BEHIND_SHARE]
        if not candidates:
            share = behind_share(points, fit, cfg.distance_threshold)
            return replace(scene, status=f"no_table: no surface in view (the largest plane has "
                                         f"{share:.0%} as many points just behind it as on it)")
        candidates = [p for p, floor in zip(candidates, floors(candidates)) if not floor]
        frames = [_frame(points, p) for p in candidates]
        best = 0 if len(candidates) == 1 else max(range(len(candidates)), key=lambda k: (
            standing_points(points, candidates[k], extent(points, candidates[k].inliers,
                                                          frames[k])),
            len(candidates[k].inliers)))
        fit = _one_surface(points, candidates[best], frames[best], cfg.distance_threshold)
    return replace(scene, table=Plane(fit.normal, fit.offset, _frame(points, fit), fit.inliers))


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
