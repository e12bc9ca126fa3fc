"""grasp: grasps a parallel-jaw gripper can execute, on each top surface's outline.

method 'antipodal' (the default): candidate contact pairs over many closing directions,
the principal-axis method and rim pinches across the walls of outlines with holes
(algorithms/candidates.py); then only those that fit the gripper's opening, are in force
closure at its friction, and whose fingers and hand, reaching `depth` below the top, hold no
point of the table or of another object; then the documented score, non-maximum
suppression and the best `top_k` (algorithms/selection.py).

method 'seed': the report's grasp points. Contact 0 is the outline point nearest to the
centre; contact 1 its mirror through the centre, found by nearest-vertex look-up
('nearest_vertex', the report's PCL variant) or by intersecting the reflected line with the
outline ('ray', its shapely variant); see algorithms/seed_grasp.py. Where the report's code
crashed (no opposite crossing, a centre outside the outline) the object gets a status.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.candidates import KINDS, candidates
from topgrasp.algorithms.collision import collisions, reach_depth
from topgrasp.algorithms.columns import in_box
from topgrasp.algorithms.grasp_metrics import closure_margin
from topgrasp.algorithms.planes import from_plane, local_offsets
from topgrasp.algorithms.seed_grasp import CENTER_MODES, OPPOSITE_MODES, grasp_center, seed_grasp
from topgrasp.algorithms.selection import grasp_scores, non_maximum_suppression
from topgrasp.model import Failed, Grasp
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    method: str = option("antipodal", "'antipodal': grasps the gripper can execute, chosen by "
                                      "score; 'seed': the report's method", choices=("antipodal",
                                                                                      "seed"))
    top_k: int = option(2, "'antipodal': most grasps kept per object", low=1)
    min_width: float = option(0.004, "'antipodal': narrower pairs are left out: on a scan's "
                                     "outline they pinch noise, not material (a bowl's rim "
                                     "wall is 4 to 6 mm), metres", low=0.0)
    directions: int = option(36, "'antipodal': closing directions tried over 180 degrees", low=1)
    spacing: float = option(0.004, "'antipodal': distance between parallel grasp lines, metres",
                            low=0.0, low_open=True)
    smoothing: float = option(0.01, "'antipodal': outline normals averaged over this much "
                                     "boundary, metres", low=0.0)
    depth: float = option(0.02, "'antipodal': how far the fingertips reach below the top, "
                                "metres (less where the object is lower)", low=0.0)
    clearance: float = option(0.002, "'antipodal': fingers and hand must keep this far from "
                                     "points of the table and of other objects, metres", low=0.0)
    nms_distance: float = option(0.01, "'antipodal': grasps whose centres are closer and ...",
                                 low=0.0)
    nms_angle_deg: float = option(15.0, "... whose closing axes differ by less are duplicates, "
                                        "degrees", low=0.0, high=90.0)
    center: str = option("auto", "'seed': 'centroid', the report's centre: an object whose "
                                 "centroid lies outside its outline gets no grasp; 'auto': the "
                                 "centroid, or the outline's most interior point when the "
                                 "centroid is outside", choices=CENTER_MODES)
    centroid: str = option("points", "'seed': the centroid of the top surface's 'points' (the "
                                     "report's PCL variant) or of its outline 'polygon' "
                                     "(alphashape variant)", choices=("points", "polygon"))
    opposite: str = option("ray", "'seed': how contact 1 is found: 'nearest_vertex' (PCL "
                                  "variant) or 'ray' (shapely variant)", choices=OPPOSITE_MODES)


TABLE_CLEARANCE = 0.005  # fingertips stay this far above the table, metres
COLLISION_BATCH = 32  # candidates checked for collisions at a time, best first


def run(scene, cfg: Config, ctx):
    find = _antipodal if cfg.method == "antipodal" else _seed
    reachable = reachable_points(scene, cfg.clearance) if cfg.method == "antipodal" else None

    def one(obj):
        if obj.top is None or obj.top.outline is None:
            return obj
        found = find(scene, obj, cfg, ctx.config.gripper, reachable)
        if isinstance(found, Failed):
            return replace(obj, status=f"no_grasp: {found.reason}")
        return replace(obj, grasps=found)

    return replace(scene, objects=tuple(map(one, scene.objects)))


def reachable_points(scene, clearance: float) -> tuple[np.ndarray, np.ndarray]:
    """The points a hand could touch, sorted by x (for cheap crops), and their object ids
    (-1: the table or no object): (P, 3) and (P,).

    Fingertips never reach below TABLE_CLEARANCE - clearance, so lower points (most of the
    table) can never be hit; leaving them out makes the collision checks cheap.
    """
    points = scene.cloud.points
    high = scene.table.height(points) >= TABLE_CLEARANCE - clearance
    owner = np.full(len(points), -1)
    for obj in scene.objects:
        owner[obj.index] = obj.id
    order = np.argsort(points[high, 0], kind="stable")
    return points[high][order], owner[high][order]


def _seed(scene, obj, cfg: Config, gripper, reachable) -> tuple[Grasp, ...] | Failed:
    top = obj.top
    centroid = (top.centroid2d if cfg.centroid == "points"
                else np.array(top.outline.centroid.coords[0]))
    centre = grasp_center(top.outline, centroid, cfg.center)
    if isinstance(centre, Failed):
        return centre
    pair = seed_grasp(top.outline, centre, cfg.opposite)
    if not pair:
        return pair
    contacts2d, normals2d = pair.contacts[None], pair.normals[None]
    contacts = _lift(scene, top, contacts2d)
    score = _scores(contacts2d, normals2d, top, gripper)
    return (_grasp("seed", contacts2d[0], normals2d[0], contacts[0], scene, top, 0.0,
                   float(score[0])),)


def _antipodal(scene, obj, cfg: Config, gripper, reachable) -> tuple[Grasp, ...] | Failed:
    top = obj.top
    narrowest = max(gripper.min_opening, cfg.min_width)
    found = candidates(top.outline, directions=cfg.directions, spacing=cfg.spacing,
                       smoothing=cfg.smoothing, min_width=narrowest,
                       max_width=gripper.max_opening, points2d=top.points2d)
    if len(found) == 0:
        return _why_none(top, gripper, f"no contact pair within the gripper's opening "
                                       f"({narrowest:g} to {gripper.max_opening:g} m)")
    # Lifting a contact to the surface can only widen its angle to the closing line, so
    # pairs that fail force closure in the plane fail in 3-D too: they go first, and the
    # others are ranked by their score in the plane.
    scores = _scores(found.contacts, found.normals, top, gripper)
    ranked = np.argsort(-scores, kind="stable")
    ranked = ranked[scores[ranked] >= 0]
    if len(ranked) == 0:
        return _why_none(top, gripper, f"no contact pair in force closure at friction "
                                       f"{gripper.friction:g}")
    depth = reach_depth(top.height, gripper, cfg.depth, table_clearance=TABLE_CLEARANCE)
    approach = -scene.table.normal
    obstacles = _obstacles(obj, reachable, top, gripper)
    # Lifting to 3-D and collisions are the costly steps, so candidates go through them
    # best first, a batch at a time, until non-maximum suppression has top_k of those that
    # pass: suppression is greedy in score order, so later (worse) candidates could not
    # change that choice.
    free, contacts, closings = [], [], []
    closing_3d = 0
    for start in range(0, len(ranked), COLLISION_BATCH):
        batch = ranked[start:start + COLLISION_BATCH]
        lifted = _lift(scene, top, found.contacts[batch])
        inward = -(found.normals[batch] @ top.plane.frame[:3, :2].T)
        ok = closure_margin(lifted, inward, gripper.friction) >= 0
        batch, lifted = batch[ok], lifted[ok]
        closing_3d += len(batch)
        if len(batch) == 0:
            continue
        axes = _closing_axes(lifted, approach)
        hits = collisions(obstacles, lifted.mean(axis=1), np.broadcast_to(approach, axes.shape),
                          axes, found.widths[batch], np.full(len(batch), depth), gripper,
                          clearance=cfg.clearance)
        free.append(batch[hits == 0])
        contacts.append(lifted[hits == 0])
        closings.append(axes[hits == 0])
        rows = np.concatenate(free)
        centres = np.concatenate(contacts).mean(axis=1)
        best = non_maximum_suppression(scores[rows], centres, np.concatenate(closings),
                                       cfg.nms_distance, cfg.nms_angle_deg, cfg.top_k)
        if len(best) == cfg.top_k:
            break
    if closing_3d == 0:
        return _why_none(top, gripper, f"no contact pair in force closure at friction "
                                       f"{gripper.friction:g}")
    if not free or len(best) == 0:
        return Failed(f"all {closing_3d} force-closure candidates collide with the table or "
                      f"other objects")
    lifted = np.concatenate(contacts)
    return tuple(_grasp(KINDS[found.kind[rows[k]]], found.contacts[rows[k]],
                        found.normals[rows[k]], lifted[k], scene, top, depth,
                        float(scores[rows[k]])) for k in best)


def _in_3d(vectors2d: np.ndarray) -> np.ndarray:
    """(..., 2) -> (..., 3) with z = 0."""
    return np.concatenate([vectors2d, np.zeros(vectors2d.shape[:-1] + (1,))], axis=-1)


def _why_none(top, gripper, reason: str) -> Failed:
    """`reason`, or, when that is the cause, that the object is wider than the gripper opens:
    its narrowest width (the short side of its minimum rotated rectangle) exceeds it."""
    if top.outline.is_empty:
        return Failed(reason)
    corners = np.asarray(top.outline.minimum_rotated_rectangle.exterior.coords)[:3]
    narrowest = float(min(np.linalg.norm(corners[1] - corners[0]),
                          np.linalg.norm(corners[2] - corners[1])))
    if narrowest <= gripper.max_opening:
        return Failed(reason)
    return Failed(f"the top is {narrowest:.3f} m across at its narrowest, wider than the "
                  f"gripper opens ({gripper.max_opening:g} m)")


def _lift(scene, top, contacts2d) -> np.ndarray:
    """(K, 2, 3) input-frame contacts of (K, 2, 2) plane contacts, on the object's surface.

    Each sits at the height of the nearest top-surface point, so a contact on a curved top (a
    banana) or on a side below it lies on the object, not on the plane above it.
    """
    frame = top.plane.frame
    normal = frame[:3, 2]
    band = scene.cloud.points[top.plane.inliers]
    flat = contacts2d.reshape(-1, 2)
    lift = local_offsets(top.points2d, (band - frame[:3, 3]) @ normal, flat)
    return (from_plane(flat, frame) + lift[:, None] * normal).reshape(len(contacts2d), 2, 3)


def _closing_axes(contacts: np.ndarray, approach: np.ndarray) -> np.ndarray:
    """(K, 3) unit closing axes, contact 0 -> 1, perpendicular to the approach."""
    d = contacts[:, 1] - contacts[:, 0]
    d = d - (d @ approach)[:, None] * approach
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _scores(contacts2d, normals2d, top, gripper) -> np.ndarray:
    """(K,) selection scores (algorithms/selection.py) from the closure margin in the top
    surface's plane; -1 where the pair is not in force closure there."""
    margins = closure_margin(_in_3d(contacts2d), _in_3d(-normals2d), gripper.friction)
    lo, hi = top.points2d.min(axis=0), top.points2d.max(axis=0)
    scores = grasp_scores(np.maximum(margins, 0.0), gripper.friction, contacts2d,
                          top.centroid2d, radius=float(np.linalg.norm(hi - lo)) / 2,
                          max_opening=gripper.max_opening)
    return np.where(margins >= 0, scores, -1.0)


def _obstacles(obj, reachable, top, gripper) -> np.ndarray:
    """Points of the table and of other objects (of the `reachable` ones, sorted by x) that
    the hand could touch in any grasp on this top."""
    points, owner = reachable
    reach = np.linalg.norm(top.points2d, axis=1).max() + gripper.max_opening / 2 \
        + gripper.finger_width + gripper.finger_length + gripper.hand_depth
    lo, hi = top.plane.frame[:3, 3] - reach, top.plane.frame[:3, 3] + reach
    first, last = np.searchsorted(points[:, 0], [lo[0], hi[0]], side="left")
    points, owner = points[first:last], owner[first:last]
    near = in_box(points, lo, hi) & (owner != obj.id)
    return points[near]


def _grasp(method: str, contacts2d, normals2d, contacts, scene, top, depth: float,
           score: float) -> Grasp:
    """A Grasp from its contacts: (2, 2) in the top surface's frame and (2, 3) lifted."""
    approach = -scene.table.normal
    closing = _closing_axes(contacts[None], approach)[0]
    center = contacts.mean(axis=0)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = (approach, closing,
                                                          np.cross(approach, closing), center)
    return Grasp(method=method, contacts2d=np.asarray(contacts2d, float),
                 normals2d=np.asarray(normals2d, float), contacts=contacts,
                 normals=normals2d @ top.plane.frame[:3, :2].T, center=center,
                 width=float(np.linalg.norm(contacts[1] - contacts[0])), approach=approach,
                 closing=closing, pose=pose, depth=depth, score=score)
