"""cluster: the objects on the table, Euclidean clusters of the points above it, split where
objects touch (algorithms/objects.py).

A cluster that does not stand on the table (taller than any tabletop object, beyond the
table's edge, the table seen beneath it) is listed in the scene's `excluded`, with the reason.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from topgrasp.algorithms import diagnostics
from topgrasp.algorithms.objects import table_objects
from topgrasp.errors import ConfigError
from topgrasp.model import Excluded, ObjectCluster
from topgrasp.options import option
from topgrasp.stages.crop import describe


@dataclass(frozen=True)
class Config:
    tolerance: float = option(
        0.015, "largest gap inside one object, metres (the report: 0.02)", low=0.0, low_open=True
    )
    min_points: int = option(100, "smallest cluster kept, points", low=1)
    max_points: int = option(25000, "largest cluster kept, points", low=1)
    min_height: float = option(
        0.01,
        "points at most this high above the table are the table's "
        "(or below it) and never part of an object, metres",
        low=0.0,
    )
    max_height: float | None = option(
        0.5,
        "clusters reaching higher above the table are not tabletop objects (people, walls), "
        "metres; null: no limit",
        low=0.0,
        low_open=True,
    )
    crease_angle: float | None = option(
        25.0,
        "split a cluster where its surface folds inwards by more than this, degrees "
        "(objects stacked or standing together; the inside of a container stays "
        "whole); null: never (the report's pipeline)",
        low=0.0,
        high=180.0,
        low_open=True,
    )
    crease_radius: float = option(
        0.008, "points this close are compared for a crease, metres", low=0.0, low_open=True
    )
    min_share: float = option(
        0.02, "a piece split off must hold this share of its cluster", low=0.0, high=1.0
    )
    footprint_split: bool = option(
        True,
        "split a cluster where its footprint seen from "
        "above narrows to a neck (tins of one height "
        "touching rim to rim); false: never",
    )
    feet: bool = option(
        True,
        "points below min_height that touch an object and stand out of "
        "the table's noise (3 sigma) are the object's: its foot, all of "
        "a marker or a clamp; false: the table's (the report)",
    )
    colour_split: bool = option(
        True,
        "cut a cluster by a level or upright plane whose two "
        "sides share (almost) no colour (boxes flush side by "
        "side or stacked; a print leaves its object's colour on "
        "both sides); false: never. Needs a scan with colours",
    )
    floors: bool = option(
        True,
        "the table's points that an object's walls enclose, seen "
        "above the table around it, are the object's: a bowl's or a "
        "tray's floor; false: the table's (the report)",
    )
    on_table: bool = option(
        True,
        "objects are the clusters that stand on the table: inside "
        "its extent, the table not seen beneath them; false: every "
        "cluster above the table plane (the report)",
    )

    def __post_init__(self):
        if self.min_points > self.max_points:
            raise ConfigError(
                f"'min_points' must not exceed 'max_points'; "
                f"got {self.min_points} > {self.max_points}"
            )


def run(scene, cfg: Config, ctx):
    points = scene.cloud.points
    table, groups, excluded = table_objects(points, scene.cloud.colors, scene.table, **asdict(cfg))
    objects = tuple(ObjectCluster(id=i, index=np.sort(g)) for i, g in enumerate(groups))
    # What the scene holds that topgrasp is not for: a table smaller than what stands on it,
    # and objects the crop cut off.
    warnings = [diagnostics.small_table(points, table.inliers, groups, table.frame)]
    if scene.beyond is not None:
        warnings.append(
            diagnostics.cropped_objects(
                scene.beyond,
                table.normal,
                table.offset,
                tolerance=cfg.tolerance,
                min_height=cfg.min_height,
                max_height=cfg.max_height,
                min_points=cfg.min_points,
                where=describe(ctx.config["crop"]),
            )
        )
    status = (
        scene.status
        if objects
        else (
            f"no_objects: no cluster of {cfg.min_points} to {cfg.max_points} points "
            f"stands on the table"
        )
    )
    return replace(
        scene,
        table=table,
        objects=objects,
        excluded=tuple(Excluded(np.sort(g), why) for g, why in excluded),
        status=status,
        warnings=scene.warnings + tuple(w for w in warnings if w),
        beyond=None,
    )  # used: later stages and stage files need it no more
