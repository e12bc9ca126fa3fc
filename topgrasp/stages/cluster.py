"""cluster: Euclidean clusters of the points above the table, split where objects touch.

Euclidean clustering joins objects that touch (stacked boxes, tins side by side); each
cluster is then cut along its sharp concave creases (algorithms.clusters.split_at_creases).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.clusters import euclidean_clusters, split_at_creases
from topgrasp.errors import ConfigError
from topgrasp.model import ObjectCluster
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    tolerance: float = option(0.015, "largest gap inside one object, metres (the report: 0.02)",
                              low=0.0, low_open=True)
    min_points: int = option(100, "smallest cluster kept, points", low=1)
    max_points: int = option(25000, "largest cluster kept, points", low=1)
    min_height: float = option(0.01, "points at most this high above the table are the table's "
                                     "(or below it) and never part of an object, metres", low=0.0)
    max_height: float | None = option(
        0.5, "clusters reaching higher above the table are not tabletop objects (people, walls), "
             "metres; null: no limit", low=0.0, low_open=True)
    crease_angle: float | None = option(
        25.0, "split a cluster where its surface folds inwards by more than this, degrees "
              "(objects stacked or standing together; the inside of a container stays "
              "whole); null: never (the report's pipeline)", low=0.0, high=180.0, low_open=True)
    crease_radius: float = option(0.008, "points this close are compared for a crease, metres",
                                  low=0.0, low_open=True)
    min_share: float = option(0.1, "a piece split off must hold this share of its cluster",
                              low=0.0, high=1.0)

    def __post_init__(self):
        if self.min_points > self.max_points:
            raise ConfigError(f"'min_points' must not exceed 'max_points'; "
                              f"got {self.min_points} > {self.max_points}")


def run(scene, cfg: Config, ctx):
    heights = scene.table.height(scene.cloud.points)
    above = np.flatnonzero(heights > cfg.min_height)
    candidates = np.take(scene.cloud.points, above, axis=0)
    groups = [above[g] for g in euclidean_clusters(candidates, cfg.tolerance, cfg.min_points,
                                                   cfg.max_points)]
    if cfg.max_height is not None:
        groups = [g for g in groups if heights[g].max() <= cfg.max_height]
    if cfg.crease_angle is not None:
        groups = split_at_creases(scene.cloud.points, groups, scene.table.frame,
                                  cfg.tolerance, cfg.crease_radius, cfg.crease_angle,
                                  cfg.min_points, cfg.min_share)
        groups.sort(key=lambda g: (-len(g), g[0]))  # ids as euclidean_clusters orders them
    objects = tuple(ObjectCluster(id=i, index=np.sort(g)) for i, g in enumerate(groups))
    status = scene.status if objects else (
        f"no_objects: no cluster of {cfg.min_points} to {cfg.max_points} points "
        f"stands on the table")
    return replace(scene, objects=objects, status=status)
