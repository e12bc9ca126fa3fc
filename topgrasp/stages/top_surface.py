"""top_surface: per object, the top plane, the band of points below it, flattened into it."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.top_surface import find_top_plane, top_surface
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    threshold: float = option(
        0.002,
        "RANSAC inlier distance of the top plane, metres (the report: 0.001)",
        low=0.0,
        low_open=True,
    )
    band: float = option(
        0.005,
        "points up to this far below the top plane belong to the top "
        "surface, metres (the report: 0.003)",
        low=0.0,
    )
    search_depth: float | None = option(
        0.02,
        "only points this far below an object's highest point may carry its top plane, "
        "metres; null: the whole object, as the report did",
        low=0.0,
        low_open=True,
    )
    max_tilt_deg: float = option(
        30.0, "largest angle between the top plane and the table, degrees", low=0.0, high=90.0
    )
    iterations: int = option(
        200, "RANSAC hypotheses at most (it stops early on a dominant plane)", low=1
    )
    min_points: int = option(20, "fewest points a top surface may have", low=3)


def run(scene, cfg: Config, ctx):
    table = scene.table
    up = table.normal

    def one(obj):
        points = np.take(scene.cloud.points, obj.index, axis=0)
        fit = find_top_plane(
            points,
            up,
            table.offset,
            threshold=cfg.threshold,
            band=cfg.band,
            search_depth=cfg.search_depth,
            max_tilt_deg=cfg.max_tilt_deg,
            iterations=cfg.iterations,
            seed=ctx.seed + obj.id,
            min_points=cfg.min_points,
        )
        if not fit:
            return replace(obj, status=f"no_top_surface: {fit.reason}")
        rows = obj.index[fit.inliers]
        return replace(
            obj,
            top=top_surface(
                np.take(scene.cloud.points, rows, axis=0), rows, fit.normal, fit.offset, table
            ),
        )

    return replace(scene, objects=tuple(map(one, scene.objects)))
