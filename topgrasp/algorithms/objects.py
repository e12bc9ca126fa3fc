"""The objects on the table: Euclidean clusters of the points above it, split where objects
touch, given their feet and floors.

Not everything above the table plane stands on the table: a cluster taller than any
tabletop object, one beyond the table's edge, or one the table is seen beneath (a robot's
arm hanging over it) is excluded, with the reason (algorithms/support.py). Euclidean
clustering joins objects that touch (stacked boxes, tins side by side); each cluster is then
cut where its footprint narrows to a neck, along its sharp concave creases
(algorithms.clusters.split_at_creases) and by colour (algorithms/colours.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from topgrasp.algorithms import support
from topgrasp.algorithms.clusters import euclidean_clusters, split_at_creases, split_footprints
from topgrasp.algorithms.colours import split_by_colour
from topgrasp.algorithms.columns import in_frame


def table_objects(
    points: np.ndarray,
    colors: np.ndarray | None,
    table,
    *,
    tolerance: float,
    min_points: int,
    max_points: int,
    min_height: float,
    max_height: float | None,
    crease_angle: float | None,
    crease_radius: float,
    min_share: float,
    footprint_split: bool,
    feet: bool,
    colour_split: bool,
    floors: bool,
    on_table: bool,
):
    """The objects among (N, 3) `points` (colours (N, 3) or None) above `table` (a Plane).

    The options are the cluster stage's (its Config documents them). Returns the table
    (its inliers without the objects' feet and floors), the objects' rows, largest first,
    and the excluded clusters as (rows, reason) pairs.
    """
    heights = support.heights(points, table.normal, table.offset)
    above = np.flatnonzero(heights > min_height)
    candidates = np.take(points, above, axis=0)
    groups, excluded = [], []
    for g in euclidean_clusters(candidates, tolerance, min_points, max_points):
        g = above[g]
        top = heights[g].max()
        if max_height is not None and top > max_height:
            excluded.append(
                (
                    g,
                    f"reaches {top:.2f} m above the table, higher than a "
                    f"tabletop object (max_height {max_height:g})",
                )
            )
        else:
            groups.append(g)
    # The table's points seen from above, once for each check that looks at the table.
    looks = on_table or floors or crease_angle is not None
    table_xy = in_frame(np.take(points, table.inliers, axis=0), table.frame) if looks else None
    if on_table and groups:
        where = support.extent(points, table.inliers, table.frame)
        groups, aside = support.standing_objects(
            points, groups, heights, table_xy, where, tolerance
        )
        excluded += aside
    # Footprints first: a stack's footprint is its lowest box's, whatever the creases leave.
    if footprint_split:
        groups = split_footprints(points, groups, table.frame, min_points)
    if crease_angle is not None:
        groups = split_at_creases(
            points,
            groups,
            table.frame,
            table_xy,
            tolerance,
            crease_radius,
            crease_angle,
            min_points,
            min_share,
        )
    if colour_split and colors is not None:
        groups = split_by_colour(points, colors, groups, table.frame, min_points)
    groups.sort(key=lambda g: (-len(g), g[0]))  # ids as euclidean_clusters orders them
    # Below min_height, what touches an object and stands out of the table's noise is the
    # object's: the table keeps the rest.
    low = support.NOISE_SIGMAS * support.table_noise(heights, table.inliers)
    if feet and groups and low < min_height:
        groups = support.grow_down(points, groups, heights, low, min_height, crease_radius)
    if floors and groups:
        groups = support.container_floors(
            points, groups, heights, table.inliers, table_xy, table.frame
        )
    if (feet or floors) and groups:
        table = replace(
            table, inliers=np.setdiff1d(table.inliers, np.concatenate(groups), assume_unique=True)
        )
    return table, groups, excluded
