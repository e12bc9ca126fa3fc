"""grasp: grasps a parallel-jaw gripper can execute, on each top surface's outline.

method 'antipodal' (the default): contact pairs over many closing directions, kept when
they fit the gripper's opening, are in force closure at its friction and leave fingers and
hand clear of other points; then the documented score, non-maximum suppression and the best
`top_k`. method 'seed': the report's grasp points, contact 1 the mirror of the outline point
nearest the centre. algorithms/grasps.py has both; an object on which the method finds no
grasp gets a status saying why.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from topgrasp.algorithms import grasps
from topgrasp.algorithms.seed_grasp import CENTER_MODES, OPPOSITE_MODES
from topgrasp.model import Failed
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    method: str = option(
        "antipodal",
        "'antipodal': grasps the gripper can execute, chosen by score; 'seed': the report's method",
        choices=("antipodal", "seed"),
    )
    top_k: int = option(2, "'antipodal': most grasps kept per object", low=1)
    min_width: float = option(
        0.002,
        "'antipodal': narrower pairs are left out: on a scan's "
        "outline they pinch noise, not material (a bowl's rim "
        "wall is 4 to 6 mm, and its outline as thin as 2 to 4 "
        "mm where the sensor sees it edge-on), metres",
        low=0.0,
    )
    directions: int = option(36, "'antipodal': closing directions tried over 180 degrees", low=1)
    spacing: float = option(
        0.004, "'antipodal': distance between parallel grasp lines, metres", low=0.0, low_open=True
    )
    smoothing: float = option(
        0.01, "'antipodal': outline normals averaged over this much boundary, metres", low=0.0
    )
    depth: float = option(
        0.02,
        "'antipodal': how far the fingertips reach below the contacts, "
        "metres (less where they are lower: the fingertips stop 5 mm "
        "above the table)",
        low=0.0,
    )
    clearance: float = option(
        0.002,
        "'antipodal': fingers and hand must keep this far from "
        "points of the table and of other objects, metres",
        low=0.0,
    )
    nms_distance: float = option(
        0.01, "'antipodal': grasps whose centres are closer and ...", low=0.0
    )
    nms_angle_deg: float = option(
        15.0, "... whose closing axes differ by less are duplicates, degrees", low=0.0, high=90.0
    )
    center: str = option(
        "auto",
        "'seed': 'centroid', the report's centre: an object whose "
        "centroid lies outside its outline gets no grasp; 'auto': the "
        "centroid, or the outline's most interior point when the "
        "centroid is outside",
        choices=CENTER_MODES,
    )
    centroid: str = option(
        "points",
        "'seed': the centroid of the top surface's 'points' (the "
        "report's PCL variant) or of its outline 'polygon' "
        "(alphashape variant)",
        choices=("points", "polygon"),
    )
    opposite: str = option(
        "ray",
        "'seed': how contact 1 is found: 'nearest_vertex' (PCL variant) or 'ray' (shapely variant)",
        choices=OPPOSITE_MODES,
    )


def run(scene, cfg: Config, ctx):
    points, table, gripper = scene.cloud.points, scene.table, ctx.config.gripper
    if cfg.method == "antipodal":
        reachable = grasps.reachable_points(points, table, scene.objects, cfg.clearance)
        middle = grasps.table_middle(points, table)
        options = antipodal_options(cfg)

        def find(obj):
            return grasps.antipodal_grasps(
                points, table, obj, reachable, middle, gripper, **options
            )
    else:

        def find(obj):
            return grasps.seed_grasps(
                points,
                table,
                obj.top,
                gripper,
                center=cfg.center,
                centroid=cfg.centroid,
                opposite=cfg.opposite,
            )

    def one(obj):
        if obj.top is None or obj.top.outline is None:
            return obj
        found = find(obj)
        if isinstance(found, Failed):
            return replace(obj, status=f"no_grasp: {found.reason}")
        return replace(obj, grasps=found)

    return replace(scene, objects=tuple(map(one, scene.objects)))


def antipodal_options(cfg: Config) -> dict:
    """The keyword arguments of algorithms.grasps.antipodal_grasps that `cfg` sets."""
    names = (
        "top_k",
        "min_width",
        "directions",
        "spacing",
        "smoothing",
        "depth",
        "clearance",
        "nms_distance",
        "nms_angle_deg",
    )
    return {name: getattr(cfg, name) for name in names}
