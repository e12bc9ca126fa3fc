"""cluster: Euclidean clusters of the points above the table, split where objects touch.

Not everything above the table plane stands on the table: a cluster taller than any
tabletop object, one beyond the table's edge, or one the table is seen beneath (a robot's
arm hanging over it) is listed in the scene's `excluded`, with the reason
(algorithms/support.py). Euclidean clustering joins objects that touch (stacked boxes, tins
side by side); each cluster is then cut along its sharp concave creases
(algorithms.clusters.split_at_creases).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms import support
from topgrasp.algorithms.clusters import euclidean_clusters, split_at_creases, split_footprints
from topgrasp.algorithms.colours import split_by_colour
from topgrasp.algorithms.columns import in_frame
from topgrasp.errors import ConfigError
from topgrasp.model import Excluded, ObjectCluster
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
    min_share: float = option(0.02, "a piece split off must hold this share of its cluster",
                              low=0.0, high=1.0)
    footprint_split: bool = option(True, "split a cluster where its footprint seen from "
                                         "above narrows to a neck (tins of one height "
                                         "touching rim to rim); false: never")
    feet: bool = option(True, "points below min_height that touch an object and stand out of "
                              "the table's noise (3 sigma) are the object's: its foot, all of "
                              "a marker or a clamp; false: the table's (the report)")
    colour_split: bool = option(True, "cut a cluster by a level or upright plane whose two "
                                      "sides share (almost) no colour (boxes flush side by "
                                      "side or stacked; a print leaves its object's colour on "
                                      "both sides); false: never. Needs a scan with colours")
    floors: bool = option(True, "the table's points that an object's walls enclose, seen "
                                "above the table around it, are the object's: a bowl's or a "
                                "tray's floor; false: the table's (the report)")
    on_table: bool = option(True, "objects are the clusters that stand on the table: inside "
                                  "its extent, the table not seen beneath them; false: every "
                                  "cluster above the table plane (the report)")

    def __post_init__(self):
        if self.min_points > self.max_points:
            raise ConfigError(f"'min_points' must not exceed 'max_points'; "
                              f"got {self.min_points} > {self.max_points}")


def run(scene, cfg: Config, ctx):
    points, table = scene.cloud.points, scene.table
    heights = support.heights(points, table.normal, table.offset)
    above = np.flatnonzero(heights > cfg.min_height)
    candidates = np.take(points, above, axis=0)
    groups, excluded = [], []
    for g in euclidean_clusters(candidates, cfg.tolerance, cfg.min_points, cfg.max_points):
        g = above[g]
        top = heights[g].max()
        if cfg.max_height is not None and top > cfg.max_height:
            excluded.append((g, f"reaches {top:.2f} m above the table, higher than a "
                                f"tabletop object (max_height {cfg.max_height:g})"))
        else:
            groups.append(g)
    # The table's points seen from above, once for each check that looks at the table.
    looks = cfg.on_table or cfg.floors or cfg.crease_angle is not None
    table_xy = in_frame(np.take(points, table.inliers, axis=0), table.frame) if looks else None
    if cfg.on_table and groups:
        where = support.extent(points, table.inliers, table.frame)
        groups, aside = support.standing_objects(points, groups, heights, table_xy, where,
                                                 cfg.tolerance)
        excluded += aside
    # Footprints first: a stack's footprint is its lowest box's, whatever the creases leave.
    if cfg.footprint_split:
        groups = split_footprints(points, groups, table.frame, cfg.min_points)
    if cfg.crease_angle is not None:
        groups = split_at_creases(points, groups, table.frame, table_xy, cfg.tolerance,
                                  cfg.crease_radius, cfg.crease_angle, cfg.min_points,
                                  cfg.min_share)
    if cfg.colour_split and scene.cloud.colors is not None:
        groups = split_by_colour(points, scene.cloud.colors, groups, table.frame,
                                 cfg.min_points)
    groups.sort(key=lambda g: (-len(g), g[0]))  # ids as euclidean_clusters orders them
    # Below min_height, what touches an object and stands out of the table's noise is the
    # object's: the table keeps the rest.
    low = support.NOISE_SIGMAS * support.table_noise(heights, table.inliers)
    if cfg.feet and groups and low < cfg.min_height:
        groups = support.grow_down(points, groups, heights, low, cfg.min_height,
                                   cfg.crease_radius)
    if cfg.floors and groups:
        groups = support.container_floors(points, groups, heights, table.inliers, table_xy,
                                          table.frame)
    if (cfg.feet or cfg.floors) and groups:
        table = replace(table, inliers=np.setdiff1d(table.inliers, np.concatenate(groups),
                                                    assume_unique=True))
    objects = tuple(ObjectCluster(id=i, index=np.sort(g)) for i, g in enumerate(groups))
    warnings = _warnings(scene, points, table, groups, cfg, ctx)
    status = scene.status if objects else (
        f"no_objects: no cluster of {cfg.min_points} to {cfg.max_points} points "
        f"stands on the table")
    return replace(scene, table=table, objects=objects,
                   excluded=tuple(Excluded(np.sort(g), why) for g, why in excluded),
                   status=status, warnings=scene.warnings + warnings,
                   beyond=None)  # used: later stages and stage files need it no more


def _warnings(scene, points, table, groups, cfg: Config, ctx) -> tuple[str, ...]:
    """What the scene holds that topgrasp is not for (algorithms/diagnostics.py): objects the
    crop cut off, and a table smaller than what stands on it."""
    from topgrasp.algorithms import diagnostics
    from topgrasp.stages.crop import describe

    found = [diagnostics.small_table(points, table.inliers, groups, table.frame)]
    if scene.beyond is not None:
        found.append(diagnostics.cropped_objects(
            scene.beyond, table.normal, table.offset, tolerance=cfg.tolerance,
            min_height=cfg.min_height, max_height=cfg.max_height, min_points=cfg.min_points,
            where=describe(ctx.config["crop"])))
    return tuple(w for w in found if w)
