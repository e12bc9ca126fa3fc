"""table: the dominant plane (RANSAC), oriented towards the sensor; it defines "up".

Real cameras look at the table obliquely, so "up" is this plane's normal, never a camera
axis. The table's points stay in the cloud (later stages check collisions against them);
the cluster stage only looks above the plane.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.planes import fit_plane, plane_frame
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


def run(scene, cfg: Config, ctx):
    points = scene.cloud.points
    fit = fit_plane(points, cfg.distance_threshold, cfg.iterations, ctx.seed, towards=SENSOR)
    if not fit:
        return replace(scene, status=f"no_table: {fit.reason}")
    share = len(fit.inliers) / len(points)
    if share < cfg.min_fraction:
        return replace(scene, status=f"no_table: the largest plane holds {share:.1%} of the "
                                     f"points, less than min_fraction {cfg.min_fraction:g}")
    centre = points[fit.inliers].mean(axis=0)
    origin = centre - (centre @ fit.normal + fit.offset) * fit.normal
    frame = plane_frame(fit.normal, origin, x_hint=np.array([1.0, 0.0, 0.0]))
    return replace(scene, table=Plane(fit.normal, fit.offset, frame, fit.inliers))
