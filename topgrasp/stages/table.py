"""table: the table plane (RANSAC), oriented towards the sensor; it defines "up".

Real cameras look at the table obliquely, so "up" is this plane's normal, never a camera
axis. The table's points stay in the cloud (later stages check collisions against them);
the cluster stage only looks above the plane.

The largest plane is not always the table: a scan that shows the floor around a table finds
the floor first. So after the largest plane, up to `planes - 1` more are fitted to what is
left above the first; one that is level with it (within LEVEL_DEG), nearer the sensor, and
holds at least LEVEL_SHARE of its points is a table standing on that floor, and replaces it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.planes import fit_plane, plane_frame
from topgrasp.algorithms.columns import column_mean
from topgrasp.model import Plane
from topgrasp.options import option

SENSOR = np.zeros(3)  # clouds are in the sensor's frame: it sits at the origin
LEVEL_DEG = 10.0
LEVEL_SHARE = 0.25


@dataclass(frozen=True)
class Config:
    distance_threshold: float = option(0.01, "RANSAC inlier distance, metres (the report: 0.01)",
                                       low=0.0, low_open=True)
    iterations: int = option(1000, "RANSAC iterations", low=1)
    min_fraction: float = option(0.05, "smallest share of the cropped points the table must hold",
                                 low=0.0, high=1.0)
    planes: int = option(2, "planes looked for: 1 takes the largest (the report); more lets a "
                            "table standing on a visible floor win over the floor", low=1)


def run(scene, cfg: Config, ctx):
    points = scene.cloud.points
    fit = fit_plane(points, cfg.distance_threshold, cfg.iterations, ctx.seed, towards=SENSOR)
    if not fit:
        return replace(scene, status=f"no_table: {fit.reason}")
    share = len(fit.inliers) / len(points)
    if share < cfg.min_fraction:
        return replace(scene, status=f"no_table: the largest plane holds {share:.1%} of the "
                                     f"points, less than min_fraction {cfg.min_fraction:g}")
    fit = _table_above_floor(points, fit, cfg, ctx.seed)
    centre = column_mean(np.take(points, fit.inliers, axis=0))
    origin = centre - (centre @ fit.normal + fit.offset) * fit.normal
    frame = plane_frame(fit.normal, origin, x_hint=np.array([1.0, 0.0, 0.0]))
    return replace(scene, table=Plane(fit.normal, fit.offset, frame, fit.inliers))


def _table_above_floor(points, first, cfg: Config, seed: int):
    """`first`, or a later plane level with it, nearer the sensor and big enough to be a table."""
    if cfg.planes == 1:
        return first
    # A table standing on the floor `first` is nearer the sensor: only points above it can
    # hold it (when `first` is the table itself, that is just the objects: a cheap search).
    above = points @ first.normal + first.offset > cfg.distance_threshold
    above[first.inliers] = False
    rest = np.flatnonzero(above)
    best = first
    for k in range(1, cfg.planes):
        if len(rest) < 3:
            break
        fit = fit_plane(np.take(points, rest, axis=0), cfg.distance_threshold, cfg.iterations,
                        seed + k, towards=SENSOR)
        if not fit:
            break
        level = fit.normal @ first.normal >= np.cos(np.radians(LEVEL_DEG))
        # offset = distance from the sensor, since the normal points towards it
        if (level and fit.offset < best.offset
                and len(fit.inliers) >= LEVEL_SHARE * len(first.inliers)):
            best = replace(fit, inliers=rest[fit.inliers])
        rest = np.delete(rest, fit.inliers)
    return best
