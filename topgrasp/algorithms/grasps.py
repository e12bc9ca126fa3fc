"""Grasps a parallel-jaw gripper can execute on one top surface's outline, and the seed's.

`antipodal_grasps`: candidate contact pairs over many closing directions, the
principal-axis method and rim pinches across the walls of outlines with holes
(algorithms/candidates.py); then only those that fit the gripper's opening, are in force
closure at its friction, and whose fingers and hand, reaching `depth` below the contacts
(less where they are low: the fingertips stop TABLE_CLEARANCE above the table, and must reach
MIN_DEPTH below the contacts), hold no point of another object or of anything else above the
table's plane; then the documented score, non-maximum suppression and the best `top_k`
(algorithms/selection.py).

`seed_grasps`: the report's grasp points. Contact 0 is the outline point nearest to the
centre; contact 1 its mirror through the centre, found by nearest-vertex look-up
('nearest_vertex', the report's PCL variant) or by intersecting the reflected line with the
outline ('ray', its shapely variant); see algorithms/seed_grasp.py. Where the report's code
crashed (no opposite crossing, a centre outside the outline) the result is a Failed.

`gripper` is anything with the gripper section's sizes and friction (topgrasp/gripper.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from topgrasp.algorithms.candidates import CANDIDATE_KINDS, candidates
from topgrasp.algorithms.collision import collisions, past_itself, reach_depth
from topgrasp.algorithms.columns import column_max, column_mean, column_min, in_box
from topgrasp.algorithms.grasp_metrics import closure_margin, cross
from topgrasp.algorithms.planes import from_plane, local_offsets
from topgrasp.algorithms.seed_grasp import grasp_center, seed_grasp
from topgrasp.algorithms.selection import (
    REFERENCE_MIN,
    grasp_scores,
    hold,
    non_maximum_suppression,
    symmetry,
)
from topgrasp.algorithms.support import extent
from topgrasp.model import Failed, Grasp

TABLE_CLEARANCE = 0.005  # fingertips stay this far above the table, metres
MIN_DEPTH = 0.003  # the fingertips reach at least this far below the contacts, metres
COLLISION_BATCH = 32  # candidates first checked for collisions at once, best first
# Two contacts of a pair whose heights differ by up to this much are put at one height
# (`_lift`), metres: the top plane's inliers spread +-2 mm (top_surface.threshold).
LEVEL_TOLERANCE = 0.003


def reachable_points(
    points: np.ndarray, table, objects, clearance: float
) -> tuple[np.ndarray, np.ndarray]:
    """Of the scene's (N, 3) `points`, with its `table` (a Plane) and `objects`, the points a
    hand could touch, sorted by x (for cheap crops), and their object ids (-1: no object):
    (P, 3) and (P,).

    Fingertips never reach below TABLE_CLEARANCE - clearance, so lower points (most of the
    table) can never be hit; leaving them out makes the collision checks cheap. The table's
    own points are no obstacles one by one either: their heights are the sensor's noise
    about the plane, which the fingertips' clearance above the plane already stands for
    (the cluster stage gives an object its foot, so a finger closing on a 2 cm clamp meets
    the clamp's points, and next to it the table's plane).
    """
    heights = table.height(points)
    high = heights >= TABLE_CLEARANCE - clearance
    high[table.inliers] = False
    owner = np.full(len(points), -1)
    for obj in objects:
        owner[obj.index] = obj.id
    rows = np.flatnonzero(high)
    rows = rows[np.argsort(points[rows, 0], kind="stable")]  # one gather of the points, not two
    return np.take(points, rows, axis=0), owner[rows]


def table_middle(points: np.ndarray, table) -> tuple[np.ndarray, np.ndarray]:
    """The middle of the `table` (a Plane, its inliers rows of `points`) and its major axis
    in its plane (both (3,), input frame): what each object's reference direction
    (algorithms/selection.py) is taken from.

    The area centroid and the major principal axis of the table's extent (the convex hull of
    its points seen from above): they come from the scene itself, so they move with it, and
    they do not depend on how densely the points lie (the voxel grid keeps 12 % more of a
    table's points once 1 mm of noise is added, most of them where it is seen obliquely,
    which moved the points' plain mean by 13 mm), only on the table's outline, which a
    millimetre of noise hardly moves.
    """
    frame = table.frame
    hull = extent(points, table.inliers, frame).hull
    ring = None if hull.is_empty else np.asarray(hull.exterior.coords)[:-1]  # anticlockwise
    centre2d = np.zeros(2) if ring is None else column_mean(ring)
    axis2d = np.array([1.0, 0.0])
    if ring is not None:
        x0, y0 = ring[:, 0] - centre2d[0], ring[:, 1] - centre2d[1]
        x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
        w = x0 * y1 - x1 * y0
        area = 0.5 * w.sum()
        if area > 0:
            cx, cy = np.sum(w * (x0 + x1)) / (6 * area), np.sum(w * (y0 + y1)) / (6 * area)
            sxx = np.sum(w * (x0 * x0 + x0 * x1 + x1 * x1)) / (12 * area) - cx * cx
            syy = np.sum(w * (y0 * y0 + y0 * y1 + y1 * y1)) / (12 * area) - cy * cy
            sxy = (
                np.sum(w * (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0)) / (24 * area) - cx * cy
            )
            _, vectors = np.linalg.eigh(np.array([[sxx, sxy], [sxy, syy]]))
            centre2d, axis2d = centre2d + [cx, cy], vectors[:, 1]
    return frame[:3, 3] + frame[:3, :2] @ centre2d, frame[:3, :2] @ axis2d


def reference_direction(up: np.ndarray, top, middle) -> np.ndarray:
    """(2,) unit, the object's reference direction in its top surface's plane: towards the
    middle of the table, or along the table's major axis when the object stands within
    REFERENCE_MIN of the middle. `up`: (3,) the table's normal; `middle`: `table_middle`'s."""
    centre, axis = middle
    normal = up
    towards = centre - top.plane.frame[:3, 3]
    towards = towards - (towards @ normal) * normal
    direction = towards if np.linalg.norm(towards) >= REFERENCE_MIN else axis
    flat = direction @ top.plane.frame[:3, :2]
    norm = np.linalg.norm(flat)
    return flat / norm if norm > 1e-12 else np.array([1.0, 0.0])


def seed_grasps(
    points: np.ndarray, table, top, gripper, *, center: str, centroid: str, opposite: str
) -> tuple[Grasp, ...] | Failed:
    """The seed method's one grasp on `top` (a TopSurface with an outline, its plane's
    inliers rows of `points`) above `table`; `center`, `opposite`: the modes of
    algorithms/seed_grasp.py; `centroid`: 'points' (the top surface's points' mean) or
    'polygon' (its outline's centroid)."""
    centroid2d = (
        top.centroid2d if centroid == "points" else np.array(top.outline.centroid.coords[0])
    )
    centre = grasp_center(top.outline, centroid2d, center)
    if isinstance(centre, Failed):
        return centre
    pair = seed_grasp(top.outline, centre, opposite)
    if not pair:
        return pair
    contacts2d, normals2d = pair.contacts[None], pair.normals[None]
    contacts = _lift(points, top, contacts2d)
    score = scorer(top, gripper)(contacts2d, normals2d)
    return (
        _grasp("seed", contacts2d[0], normals2d[0], contacts[0], table, top, 0.0, float(score[0])),
    )


def antipodal_grasps(
    points: np.ndarray,
    table,
    obj,
    reachable,
    middle,
    gripper,
    *,
    top_k: int,
    min_width: float,
    directions: int,
    spacing: float,
    smoothing: float,
    depth: float,
    clearance: float,
    nms_distance: float,
    nms_angle_deg: float,
) -> tuple[Grasp, ...] | Failed:
    """The best `top_k` grasps on `obj`'s top surface (it has an outline; its rows are rows
    of `points`) above `table`. `reachable`: `reachable_points` of the scene (with the same
    `clearance`); `middle`: `table_middle`'s. The options are the grasp stage's (its
    Config documents them)."""
    top = obj.top
    found, score_of = _candidates(
        top, table, middle, gripper, directions, spacing, smoothing, min_width
    )
    if len(found) == 0:
        return _why_none(
            top,
            gripper,
            f"no contact pair within the gripper's opening "
            f"({max(gripper.min_opening, min_width):g} to {gripper.max_opening:g} m)",
        )
    # Lifting the contacts to the surface can only tilt the closing line against the (level)
    # contact normals, so the closure margin in 3-D is never more than in the plane (and the
    # same where `_lift` levels the pair): pairs that fail force closure in the plane fail
    # in 3-D too, they go first, and the others are ranked by their score in the plane, a
    # bound of their score with the 3-D margin (the one the quality metrics show), which
    # replaces it once they are lifted.
    scores = score_of(found.contacts, found.normals)
    ranked = np.argsort(-scores, kind="stable")
    ranked = ranked[scores[ranked] >= 0]
    if len(ranked) == 0:
        return _why_none(
            top, gripper, f"no contact pair in force closure at friction {gripper.friction:g}"
        )
    approach = -table.normal
    obstacles = _obstacles(obj.id, reachable, top, gripper)
    own = _own_points(obj.id, reachable)
    # Lifting to 3-D and collisions are the costly steps, so candidates go through them
    # best first, a batch at a time, until non-maximum suppression has top_k of those that
    # pass: suppression is greedy in score order, so later (worse) candidates could not
    # change that choice. Each batch is twice the last: where most candidates collide (an
    # object beside a taller one), a call per 32 paid the collision check's set-up 8 times.
    free, contacts, closings, depths, openings = [], [], [], [], []
    closing_3d = reaching = clearing = 0
    highest = -np.inf  # the highest grasp centre above the table, of those in force closure
    start, size = 0, COLLISION_BATCH
    while start < len(ranked):
        batch = ranked[start : start + size]
        start += size
        size *= 2
        lifted = _lift(points, top, found.contacts[batch], level=True)
        inward = -(found.normals[batch] @ top.plane.frame[:3, :2].T)
        margins = closure_margin(lifted, inward, gripper.friction)
        ok = margins >= 0
        batch, lifted = batch[ok], lifted[ok]
        # scored again with the 3-D margin, the one the quality stage reports (the plane's
        # where the contacts were levelled; lower where they lie at different heights)
        scores[batch] = score_of(found.contacts[batch], found.normals[batch], margins=margins[ok])
        closing_3d += len(batch)
        if len(batch) == 0:
            continue
        deep, held, high = _fingertip_depths(table, lifted, gripper, depth)
        highest = max(highest, high)
        batch, lifted, deep = batch[held], lifted[held], deep[held]
        reaching += len(batch)
        if len(batch) == 0:
            continue
        axes = _closing_axes(lifted, approach)
        frame = (lifted.mean(axis=1), np.broadcast_to(approach, axes.shape), axes)
        opened, deep = past_itself(
            own, *frame, found.widths[batch], deep, gripper, clearance=clearance
        )
        clear = deep >= MIN_DEPTH
        batch, lifted, deep, axes, opened = (
            batch[clear],
            lifted[clear],
            deep[clear],
            axes[clear],
            opened[clear],
        )
        clearing += len(batch)
        if len(batch) == 0:
            continue
        hits = collisions(
            obstacles,
            lifted.mean(axis=1),
            np.broadcast_to(approach, axes.shape),
            axes,
            opened,
            deep,
            gripper,
            clearance=clearance,
        )
        free.append(batch[hits == 0])
        contacts.append(lifted[hits == 0])
        closings.append(axes[hits == 0])
        depths.append(deep[hits == 0])
        openings.append(opened[hits == 0])
        rows = np.concatenate(free)
        centres = np.concatenate(contacts).mean(axis=1)
        best = non_maximum_suppression(
            scores[rows], centres, np.concatenate(closings), nms_distance, nms_angle_deg, top_k
        )
        # the candidates not checked yet score at most their score in the plane
        bound = scores[ranked[start]] if start < len(ranked) else -np.inf
        if len(best) == top_k and scores[rows[best]].min() >= bound:
            break
    if closing_3d == 0:
        return _why_none(
            top, gripper, f"no contact pair in force closure at friction {gripper.friction:g}"
        )
    if reaching == 0:
        return Failed(
            f"too low: the contacts are at most {highest:.3f} m above the table, "
            f"and fingertips kept {TABLE_CLEARANCE:g} m above it cannot reach "
            f"{MIN_DEPTH:g} m below them"
        )
    if clearing == 0:
        return Failed(
            f"the object is in its own way: the fingers of all {reaching} force-closure "
            f"candidates would meet it less than {MIN_DEPTH:g} m below the contacts, and "
            f"cannot open past it"
        )
    if not free or len(best) == 0:
        return Failed(
            f"all {reaching} force-closure candidates collide with the table or other objects"
        )
    lifted, depths, opened = map(np.concatenate, (contacts, depths, openings))
    chosen = [
        _grasp(
            CANDIDATE_KINDS[found.kind[rows[k]]],
            found.contacts[rows[k]],
            found.normals[rows[k]],
            lifted[k],
            table,
            top,
            float(depths[k]),
            float(scores[rows[k]]),
            float(opened[k]),
        )
        for k in best
    ]
    # The object's grasps are chosen by the score in the plane, which the sensor's noise
    # hardly moves; how well the best of them holds (selection.hold: the fingers opening
    # past the object, stopping short) then scales them all, ranking this object's grasps
    # against other objects' by how well they hold, without changing the choice.
    best_one = chosen[0]
    factor = hold(
        np.array([best_one.width]),
        np.array([best_one.opening]),
        np.array([best_one.depth]),
        depth,
        gripper.max_opening,
    )[0]
    return tuple(replace(g, score=g.score * factor) for g in chosen)


#: The geometric checks a candidate meets in antipodal_grasps, in order, and what passing
#: them all but losing to a better neighbour is called.
CHECKS = ("closure_plane", "closure_3d", "reach", "itself", "collision", "suppressed")


def rejected_candidates(
    points: np.ndarray,
    table,
    obj,
    reachable,
    middle,
    gripper,
    *,
    per_check: int,
    kept: tuple[Grasp, ...] = (),
    **options,
) -> dict[str, tuple[Grasp, ...]]:
    """For a study of the checks (sim/study.py): the best `per_check` candidates of `obj`
    that each check of CHECKS rejected first, as Grasps, found as antipodal_grasps finds
    its own (same arguments, `options` its keyword ones) but every candidate taken through
    every check at once. A rejected grasp's score is its score in the plane, negative for
    the plane's closure; `suppressed` are those that passed every check and lost to a
    better neighbour (non-maximum suppression) or to the `top_k` limit: not the grasps
    `kept`, antipodal_grasps' own for this object."""
    top = obj.top
    found, score_of = _candidates(
        top,
        table,
        middle,
        gripper,
        options["directions"],
        options["spacing"],
        options["smoothing"],
        options["min_width"],
    )
    out: dict[str, tuple[Grasp, ...]] = {check: () for check in CHECKS}
    if len(found) == 0:
        return out
    scores = score_of(found.contacts, found.normals)
    order = np.argsort(-scores, kind="stable")
    lifted = _lift(points, top, found.contacts[order], level=True)
    inward = -(found.normals[order] @ top.plane.frame[:3, :2].T)
    deep, held, _ = _fingertip_depths(table, lifted, gripper, options["depth"])
    approach = -table.normal
    frame = (
        lifted.mean(axis=1),
        np.broadcast_to(approach, (len(order), 3)),
        _closing_axes(lifted, approach),
        found.widths[order],
    )
    opened, deep = past_itself(
        _own_points(obj.id, reachable),
        *frame,
        np.maximum(deep, 0.0),
        gripper,
        clearance=options["clearance"],
    )
    hits = collisions(
        _obstacles(obj.id, reachable, top, gripper),
        *frame[:3],
        opened,
        np.maximum(deep, 0.0),
        gripper,
        clearance=options["clearance"],
    )
    failed = np.select(
        [
            scores[order] < 0,
            closure_margin(lifted, inward, gripper.friction) < 0,
            ~held,
            deep < MIN_DEPTH,
            hits > 0,
        ],
        [0, 1, 2, 3, 4],
        default=5,
    )
    kept_centres = [g.center for g in kept]
    for k, check in enumerate(CHECKS):
        rows = np.flatnonzero(failed == k)
        if check == "suppressed":  # not the grasps that were kept
            centres = lifted[rows].mean(axis=1)
            rows = rows[[not any(np.allclose(c, g) for g in kept_centres) for c in centres]]
        rows = rows[:per_check]
        out[check] = tuple(
            _grasp(
                CANDIDATE_KINDS[found.kind[order[r]]],
                found.contacts[order[r]],
                found.normals[order[r]],
                lifted[r],
                table,
                top,
                float(max(deep[r], 0.0)),
                float(scores[order[r]]),
                float(opened[r]),
            )
            for r in rows
        )
    return out


def _candidates(top, table, middle, gripper, directions, spacing, smoothing, min_width):
    """The contact pairs on `top`'s outline within the gripper's opening
    (algorithms/candidates.py), and the function that scores them (`scorer`)."""
    # besides the sweep's lines, one through the centre along the object's reference
    # direction: on a round top the grasp preferred (algorithms/selection.py) is exactly
    # there, not wherever the sweep's 5-degree grid happens to fall with the noise
    reference = reference_direction(table.normal, top, middle)
    found = candidates(
        top.outline,
        directions=directions,
        spacing=spacing,
        smoothing=smoothing,
        min_width=max(gripper.min_opening, min_width),
        max_width=gripper.max_opening,
        points2d=top.points2d,
        through=reference[None],
    )
    return found, scorer(top, gripper, reference)


def _fingertip_depths(table, lifted: np.ndarray, gripper, desired: float):
    """How far the fingertips reach below each of (K, 2, 3) lifted contact pairs' centres:
    `desired`, less where the centre is lower, never closer than TABLE_CLEARANCE to the
    table (a centre on a 1.5 cm marker's side gets 1 cm or less, not the top's depth). Returns
    the (K,) depths, (K,) bool: they reach at least MIN_DEPTH below the contacts (else the
    fingers would hold nothing), and the highest centre above the table (m)."""
    heights = table.height(lifted.mean(axis=1))
    deep = reach_depth(heights, gripper, desired, table_clearance=TABLE_CLEARANCE)
    return deep, deep >= MIN_DEPTH, float(heights.max())


def _in_3d(vectors2d: np.ndarray) -> np.ndarray:
    """(..., 2) -> (..., 3) with z = 0."""
    return np.concatenate([vectors2d, np.zeros(vectors2d.shape[:-1] + (1,))], axis=-1)


def _why_none(top, gripper, reason: str) -> Failed:
    """`reason`, or, when that is the cause, that the object is wider than the gripper opens:
    its narrowest width (the short side of its minimum rotated rectangle) exceeds it."""
    if top.outline.is_empty:
        return Failed(reason)
    corners = np.asarray(top.outline.minimum_rotated_rectangle.exterior.coords)[:3]
    narrowest = float(
        min(np.linalg.norm(corners[1] - corners[0]), np.linalg.norm(corners[2] - corners[1]))
    )
    if narrowest <= gripper.max_opening:
        return Failed(reason)
    return Failed(
        f"the top is {narrowest:.3f} m across at its narrowest, wider than the "
        f"gripper opens ({gripper.max_opening:g} m)"
    )


def _lift(points, top, contacts2d, level: bool = False) -> np.ndarray:
    """(K, 2, 3) input-frame contacts of (K, 2, 2) plane contacts, on the object's surface.

    Each sits at the height of the nearest top-surface point, so a contact on a curved top (a
    banana) or on a side below it lies on the object, not on the plane above it. `level`:
    the two heights of a pair move towards each other by up to LEVEL_TOLERANCE in all (the
    grasp's centre stays where it was): heights that close differ by the scan's noise (the
    top plane's inliers spread 2 mm either side), and across a 5 mm rim wall such a
    difference would tilt the closing line by tens of degrees against the level contact
    normals, a closure margin the fingers, closing level, do not see. A larger difference
    (a pinch across a lid's edge, one contact on the lid and one on the rim below) keeps
    what exceeds the tolerance, and its closure margin shows it.
    """
    frame = top.plane.frame
    normal = frame[:3, 2]
    band = np.take(points, top.plane.inliers, axis=0)
    flat = contacts2d.reshape(-1, 2)
    lift = local_offsets(top.points2d, (band - frame[:3, 3]) @ normal, flat).reshape(-1, 2)
    if level:
        mean, half = lift.mean(axis=1, keepdims=True), 0.5 * (lift[:, 1:] - lift[:, :1])
        half = np.sign(half) * np.maximum(np.abs(half) - 0.5 * LEVEL_TOLERANCE, 0.0)
        lift = mean + np.concatenate([-half, half], axis=1)
    return from_plane(flat, frame).reshape(-1, 2, 3) + lift[..., None] * normal


def _closing_axes(contacts: np.ndarray, approach: np.ndarray) -> np.ndarray:
    """(K, 3) unit closing axes, contact 0 -> 1, perpendicular to the approach."""
    d = contacts[:, 1] - contacts[:, 0]
    d = d - (d @ approach)[:, None] * approach
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def scorer(top, gripper, reference2d=None):
    """The selection score (algorithms/selection.py) of contact pairs on `top`, with the
    object's reference direction (None: the seed method's one grasp, nothing to choose
    among) and its top's symmetry: a function (contacts2d (K, 2, 2), normals2d (K, 2, 2),
    margins=None) -> (K,) scores, -1 where the pair is not in force closure. `margins` (K,)
    radians, the 3-D closure margins; by default the ones in the top surface's plane, which
    are never lower (lifting the contacts can only tilt the closing line against the normals).

    What depends on the top alone (its radius, and its symmetry, from the covariance of all
    its points) is computed here once, not again for every batch of candidates scored."""
    lo, hi = column_min(top.points2d), column_max(top.points2d)
    radius = float(np.linalg.norm(hi - lo)) / 2
    top_symmetry = symmetry(top.points2d) if reference2d is not None else 0.0

    def scores(contacts2d, normals2d, margins=None) -> np.ndarray:
        if margins is None:
            margins = closure_margin(_in_3d(contacts2d), _in_3d(-normals2d), gripper.friction)
        values = grasp_scores(
            np.maximum(margins, 0.0),
            gripper.friction,
            contacts2d,
            top.centroid2d,
            radius=radius,
            max_opening=gripper.max_opening,
            reference2d=reference2d,
            symmetry=top_symmetry,
        )
        return np.where(margins >= 0, values, -1.0)

    return scores


def _obstacles(obj_id: int, reachable, top, gripper) -> np.ndarray:
    """Points of the table and of other objects (of the `reachable` ones, sorted by x) that
    the hand could touch in any grasp on this top."""
    points, owner = reachable
    reach = (
        np.linalg.norm(top.points2d, axis=1).max()
        + gripper.max_opening / 2
        + gripper.finger_width
        + gripper.finger_length
        + gripper.hand_depth
    )
    lo, hi = top.plane.frame[:3, 3] - reach, top.plane.frame[:3, 3] + reach
    first, last = np.searchsorted(points[:, 0], [lo[0], hi[0]], side="left")
    points, owner = points[first:last], owner[first:last]
    near = in_box(points, lo, hi) & (owner != obj_id)
    return np.take(points, np.flatnonzero(near), axis=0)


def _own_points(obj_id: int, reachable) -> np.ndarray:
    """The object's own points of the `reachable` ones."""
    points, owner = reachable
    return np.take(points, np.flatnonzero(owner == obj_id), axis=0)


def _grasp(
    method: str,
    contacts2d,
    normals2d,
    contacts,
    table,
    top,
    depth: float,
    score: float,
    opening: float = 0.0,
) -> Grasp:
    """A Grasp from its contacts: (2, 2) in the top surface's frame and (2, 3) lifted; the
    fingers open to `opening`, or to the contacts' distance where that is wider."""
    approach = -table.normal
    closing = _closing_axes(contacts[None], approach)[0]
    center = contacts.mean(axis=0)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = (
        approach,
        closing,
        cross(approach, closing),
        center,
    )
    width = float(np.linalg.norm(contacts[1] - contacts[0]))
    return Grasp(
        method=method,
        contacts2d=np.asarray(contacts2d, float),
        normals2d=np.asarray(normals2d, float),
        contacts=contacts,
        normals=normals2d @ top.plane.frame[:3, :2].T,
        center=center,
        width=width,
        opening=max(width, opening),
        approach=approach,
        closing=closing,
        pose=pose,
        depth=depth,
        score=score,
    )
