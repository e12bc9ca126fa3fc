"""Does a parallel-jaw gripper fit: its opening, its reach, and what its boxes would hit.

A grasp found on a top surface's outline is two points; the hand around them is three
boxes (two fingers and the hand's body), after GPD's hand model. This module counts the
scene points inside those boxes, clamps how deep the fingers may reach, and checks the
opening.

The grasp frame (the columns of `Grasp.pose`):

- origin: the grasp centre, the midpoint of the two contacts, at contact height;
- x: the approach, unit, the direction the hand moves in (down into the table for a top
  grasp), so "deeper" is larger x;
- y: the closing axis, unit, from contact 0 to contact 1;
- z: x cross y.

With the fingers opened to `width` w and the fingertips `depth` d below the contacts
(at x = d), and the gripper's dimensions L = finger_length, H = hand_depth,
t = finger_thickness, f = finger_width, M = max_opening:

=========  ==================  ==============================  ===========
box        x                   y                               z
=========  ==================  ==============================  ===========
finger 0   [d - L, d]          [-w/2 - f, -w/2]                [-t/2, t/2]
finger 1   [d - L, d]          [w/2, w/2 + f]                  [-t/2, t/2]
hand       [d - L - H, d - L]  [-M/2 - f, M/2 + f]             [-t/2, t/2]
=========  ==================  ==============================  ===========

The hand keeps its full width however far the fingers close.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from scipy.spatial import cKDTree

from topgrasp.algorithms.columns import in_box
from topgrasp.algorithms.grasp_metrics import cross

# Points within this distance (m) of a finger's inner face, on the object's side, are the
# object's own: the contacts sit exactly on those faces, and the rounding of a frame change
# must not push a contact into its own finger.
FACE_TOLERANCE = 1e-9

# How far (m) an axis may be from unit length, or the two axes from orthogonal.
_AXIS_TOLERANCE = 1e-6


class GripperSizes(Protocol):
    """A parallel-jaw gripper's sizes (metres), as the config's `gripper` section gives them
    (topgrasp/gripper.py documents each)."""

    max_opening: float
    min_opening: float
    finger_width: float
    finger_thickness: float
    finger_length: float
    hand_depth: float


def gripper_boxes(gripper: GripperSizes, width: float, depth: float) -> np.ndarray:
    """The gripper's three boxes in the grasp frame, exactly as in the module's table.

    width : the opening (m), the distance between the fingers' inner faces
    depth : how far (m) the fingertips reach below the contacts (the x of the fingertips)
    Returns (3, 2, 3) float64: [min corner, max corner] (x, y, z) of finger 0 (the -y side),
    finger 1 (the +y side) and the hand. No clearance is included; `collisions` grows them.
    """
    g = gripper
    half_w, half_t = width / 2.0, g.finger_thickness / 2.0
    half_hand = g.max_opening / 2.0 + g.finger_width
    root = depth - g.finger_length  # where the fingers meet the hand
    return np.array(
        [
            [[root, -half_w - g.finger_width, -half_t], [depth, -half_w, half_t]],
            [[root, half_w, -half_t], [depth, half_w + g.finger_width, half_t]],
            [[root - g.hand_depth, -half_hand, -half_t], [root, half_hand, half_t]],
        ],
        dtype=float,
    )


def to_grasp_frame(
    points: np.ndarray, center: np.ndarray, approach: np.ndarray, closing: np.ndarray
) -> np.ndarray:
    """(N, 3) points from the input frame into one grasp's frame.

    points  : (N, 3) input frame
    center  : (3,) the grasp centre, input frame
    approach, closing : (3,) unit and orthogonal, input frame (the pose's first two columns)
    Returns (N, 3): (x along approach, y along closing, z along approach x closing).
    Raises ValueError when the axes are not unit or not orthogonal (within 1e-6).
    """
    rot = _rotations(np.asarray(approach, float)[None], np.asarray(closing, float)[None])[0]
    return (np.asarray(points, float) - np.asarray(center, float)) @ rot.T


def collisions(
    obstacles: np.ndarray,
    centers: np.ndarray,
    approaches: np.ndarray,
    closings: np.ndarray,
    widths: np.ndarray,
    depths: np.ndarray,
    gripper: GripperSizes,
    clearance: float = 0.002,
) -> np.ndarray:
    """How many obstacle points each grasp's gripper would hit.

    obstacles  : (N, 3) points, input frame (the scene, the table included; the grasped
                 object's own points may be included, see below)
    centers    : (K, 3) grasp centres, input frame
    approaches : (K, 3) unit approach axes; closings : (K, 3) unit closing axes, orthogonal
                 to the approaches
    widths     : (K,) openings (m); depths : (K,) fingertip depths below the centres (m)
    clearance  : (m) >= 0, the margin a point must keep from the gripper
    Returns (K,) int64: the number of obstacle points inside finger 0, finger 1 or the hand
    (each point counted once per grasp).

    The boxes are those of `gripper_boxes`, every face grown outwards by `clearance`
    (closed intervals) except two kinds of face that face the object:

    - a finger's inner face is not grown: finger 1 counts w/2 + FACE_TOLERANCE < y
      <= w/2 + f + clearance, finger 0 mirrored. The contacts sit on those faces;
    - the hand's lower face (its palm) is grown downwards only outside the gap between
      the fingers. The gap, x > d - L and |y| <= w/2 + FACE_TOLERANCE (any z), is where the
      object stands between the fingers, and no point in it is ever counted.

    So between the fingers only points at or above the palm (x <= d - L) count. With the
    fingertips a full finger_length deep the palm is at the contacts' height, and the
    object's own top points that noise puts above it count: ask for a shallower depth to
    leave the palm a margin.

    To be fast on ~1e5 points, the obstacles are first cropped to the bounding box of all
    the grasps' boxes, then a k-d tree of the remainder pairs each grown box with the
    points within its half-diagonal of its centre; only those pairs are tested.
    Obstacle rows with a NaN coordinate are ignored (they lie in no box).
    Raises ValueError on mismatched shapes, a negative clearance, non-finite centres, widths
    or depths, negative widths, or non-orthonormal axes.
    """
    obstacles = np.asarray(obstacles, float).reshape(-1, 3)
    centers = np.asarray(centers, float).reshape(-1, 3)
    k = len(centers)
    widths = np.broadcast_to(np.asarray(widths, float), (k,))
    depths = np.broadcast_to(np.asarray(depths, float), (k,))
    if not clearance >= 0:
        raise ValueError(f"clearance must be >= 0, got {clearance}")
    if not (
        np.isfinite(centers).all()
        and np.isfinite(depths).all()
        and np.isfinite(widths).all()
        and (widths >= 0).all()
    ):
        raise ValueError("centres, depths and widths must be finite, widths >= 0")
    rot = _rotations(
        np.asarray(approaches, float).reshape(-1, 3), np.asarray(closings, float).reshape(-1, 3)
    )
    if len(rot) != k:
        raise ValueError(f"{k} centres but {len(rot)} axis pairs")
    counts = np.zeros(k, np.int64)
    if k == 0 or len(obstacles) == 0:
        return counts

    g, c = gripper, clearance
    # One ball per grown box, about its centre with its half-diagonal as radius. The pairs
    # to test are the cost, and the gripper is a thin slab with a gap between the fingers:
    # three tight balls hold ~60% of the pairs of one ball about the whole gripper (a
    # cluttered 150k-point scene). (A finger opened wider than max_opening, which
    # opening_ok refuses, just moves its ball: it is still tested.)
    root = depths - g.finger_length  # where the fingers meet the hand
    half_z = g.finger_thickness / 2.0 + c
    hand_half = np.array([g.hand_depth / 2.0 + c, g.max_opening / 2.0 + g.finger_width + c, half_z])
    finger_half = np.array([g.finger_length / 2.0 + c, (g.finger_width + c) / 2.0, half_z])
    hand_mid = centers + (root - g.hand_depth / 2.0)[:, None] * rot[:, 0]
    finger_y = (widths + g.finger_width + c) / 2.0  # the inner face is not grown
    finger_x = (depths - g.finger_length / 2.0)[:, None] * rot[:, 0]
    finger_mid = np.concatenate(
        [
            centers + finger_x - finger_y[:, None] * rot[:, 1],
            centers + finger_x + finger_y[:, None] * rot[:, 1],
        ]
    )
    hand_r, finger_r = float(np.linalg.norm(hand_half)), float(np.linalg.norm(finger_half))

    # A plain comparison first: building a tree over 2e5 points costs more than testing
    # them against one box, and most of a scene is far from every grasp. Column by column
    # (columns.py): numpy's (N, 3) comparisons and row reductions are several times slower.
    lo = np.minimum(hand_mid.min(axis=0) - hand_r, finger_mid.min(axis=0) - finger_r)
    hi = np.maximum(hand_mid.max(axis=0) + hand_r, finger_mid.max(axis=0) + finger_r)
    points = obstacles[in_box(obstacles, lo, hi)]
    if len(points) == 0:
        return counts
    # An unbalanced, uncompacted tree builds in half the time and queries about as fast.
    tree = cKDTree(points, balanced_tree=False, compact_nodes=False)

    # Per-pair work is gathers; 1-D np.take on contiguous columns is several times faster
    # than fancy-indexing rows of (K, 3, 3).
    cols = [np.ascontiguousarray(points[:, i]) for i in range(3)]
    origin = [np.ascontiguousarray(centers[:, i]) for i in range(3)]
    axes = [[np.ascontiguousarray(rot[:, a, i]) for i in range(3)] for a in range(3)]

    def near(mids, radius, owner):
        """(grasp, x, y, z, ball) of each point within `radius` of a ball centre and
        within the boxes' z extent, with x, y, z in the grasp's frame."""
        pairs = cKDTree(mids).sparse_distance_matrix(tree, radius, output_type="ndarray")
        ball = pairs["i"].astype(np.intp)
        grasp = np.take(owner, ball)
        rel = [np.take(cols[i], pairs["j"]) - np.take(origin[i], grasp) for i in range(3)]

        def along(a, grasp, rel):
            return sum(rel[i] * np.take(axes[a][i], grasp) for i in range(3))

        # The boxes are a thin slab in z: testing z first leaves x and y to a fraction
        # of the pairs (about a quarter in the same scene).
        z = along(2, grasp, rel)
        keep = np.flatnonzero(np.abs(z) <= half_z)
        grasp, ball, rel = grasp[keep], ball[keep], [r[keep] for r in rel]
        return grasp, along(0, grasp, rel), along(1, grasp, rel), z[keep], ball

    def in_hand(grasp, x, y, z):
        ay, top = np.abs(y), root[grasp]
        gap = (x > top) & (ay <= widths[grasp] / 2.0 + FACE_TOLERANCE)
        return (
            (x >= top - g.hand_depth - c)
            & (x <= top + c)
            & (ay <= hand_half[1])
            & (np.abs(z) <= half_z)
            & ~gap
        )

    def in_finger(side, grasp, x, y, z):
        # side * y: a ball may reach the other finger too (they touch when w is small), and
        # it must count only its own.
        sy, half_w = side * y, widths[grasp] / 2.0
        return (
            (x >= root[grasp] - c)
            & (x <= depths[grasp] + c)
            & (sy > half_w + FACE_TOLERANCE)
            & (sy <= half_w + g.finger_width + c)
            & (np.abs(z) <= half_z)
        )

    ids = np.arange(k)
    hand = near(hand_mid, hand_r, ids)
    fingers = near(finger_mid, finger_r, np.concatenate([ids, ids]))
    side = np.repeat([-1.0, 1.0], k)[fingers[4]]
    # A point in both the hand and a finger (their grown boxes overlap) is the hand's; the
    # two fingers are disjoint (y > w/2 against y < -w/2), so each point counts once.
    counts += np.bincount(hand[0][in_hand(*hand[:4])], minlength=k)
    finger_hit = in_finger(side, *fingers[:4]) & ~in_hand(*fingers[:4])
    counts += np.bincount(fingers[0][finger_hit], minlength=k)
    return counts


def past_itself(
    own: np.ndarray,
    centers: np.ndarray,
    approaches: np.ndarray,
    closings: np.ndarray,
    widths: np.ndarray,
    depths: np.ndarray,
    gripper: GripperSizes,
    clearance: float = 0.002,
    margin: float = 0.003,
) -> tuple[np.ndarray, np.ndarray]:
    """How the fingers pass the grasped object's own points on their way down, where it
    widens below its contacts (a can's shoulder under its lid, a banana's flanks under its
    top band, a box's body under a tilted top) or curves in under a finger (a bowl's inside
    under a rim pinch).

    own      : (N, 3) the object's own points, input frame
    centers, approaches, closings, widths, depths : as `collisions` takes them
    margin   : (m) own points closer than this to a contact's line along the closing axis
               are the contact's own face (the sensor's noise), never in the way
    Returns (K,) openings and (K,) depths. Where a finger at the contacts (`margin` out)
    would sweep into own points, the fingers open past the farthest of them, when the
    gripper opens that far and nothing of the object is then in their way: closing from
    there, they meet the object where it is widest, as a real hand does. Otherwise they
    stop `clearance` above the highest of them, and the hand's body above whatever of the
    object it would meet (a depth below the grasp stage's least holds nothing).
    """
    openings = np.asarray(widths, float).copy()
    depths = np.asarray(depths, float).copy()
    hits = collisions(
        own,
        centers,
        approaches,
        closings,
        openings + 2 * margin,
        depths,
        gripper,
        clearance=clearance,
    )
    half_t = gripper.finger_thickness / 2 + clearance
    reach = gripper.finger_width + clearance
    for k in np.flatnonzero(hits):
        local = to_grasp_frame(own, centers[k], approaches[k], closings[k])
        across = np.abs(local[:, 1])
        column = (
            (np.abs(local[:, 2]) <= half_t)
            & (local[:, 0] >= depths[k] - gripper.finger_length)
            & (local[:, 0] <= depths[k] + clearance)
        )

        swept = column & (across > openings[k] / 2 + margin)
        swept &= across <= gripper.max_opening / 2 + margin
        wide = 2.0 * float(across[swept].max()) if swept.any() else openings[k]
        side = across - wide / 2 - margin
        if wide <= gripper.max_opening and not (column & (side > 0) & (side <= reach)).any():
            openings[k] = wide
            continue
        side = across - openings[k] / 2 - margin
        met = column & (side > 0) & (side <= reach)
        if met.any():
            depths[k] = min(depths[k], float(local[met, 0].min()) - clearance)
        else:  # the hand's body, above the fingers, meets it: the palm stops above it
            palm = depths[k] - gripper.finger_length
            hand = (
                (np.abs(local[:, 2]) <= half_t)
                & (across <= gripper.max_opening / 2 + reach)
                & (local[:, 0] <= palm + clearance)
                & (local[:, 0] >= palm - gripper.hand_depth - clearance)
            )
            if hand.any():
                top = float(local[hand, 0].min())
                depths[k] = min(depths[k], top + gripper.finger_length - clearance)
    return openings, depths


def opening_ok(widths: np.ndarray, gripper: GripperSizes) -> np.ndarray:
    """(K,) bool: min_opening <= width <= max_opening for each of the (K,) widths (m).

    NaN widths are rejected.
    """
    widths = np.asarray(widths, float)
    return (widths >= gripper.min_opening) & (widths <= gripper.max_opening)


def reach_depth(top_height, gripper: GripperSizes, desired: float, table_clearance: float = 0.005):
    """How far (m) the fingertips may go below a grasp's contacts.

    top_height      : (m) the contacts above the table (float or (K,) array)
    desired         : (m) the depth asked for (e.g. half the object's height); inf for
                      "as deep as allowed"
    table_clearance : (m) the gap the fingertips keep above the table
    Returns max(0, min(desired, finger_length, top_height - table_clearance)), a float or
    a (K,) array like `top_height`: never more than the fingers are long (any deeper and
    the hand would sink into the top surface), never closer to the table than
    table_clearance, and 0 (fingertips at contact height, the fingers just touching the
    top's rim) when the contacts are lower than table_clearance or `desired` is negative;
    such a grasp holds nothing, which the caller should judge.
    Raises ValueError when any argument is NaN (min and max would pick an arbitrary side).
    """
    heights = np.asarray(top_height, float)
    if np.isnan(heights).any() or np.isnan([desired, table_clearance]).any():
        raise ValueError(
            f"NaN in reach_depth({top_height}, desired={desired}, "
            f"table_clearance={table_clearance})"
        )
    depth = np.maximum(
        0.0, np.minimum(min(float(desired), gripper.finger_length), heights - table_clearance)
    )
    return float(depth) if depth.ndim == 0 else depth


def _rotations(approaches: np.ndarray, closings: np.ndarray) -> np.ndarray:
    """(K, 3, 3) input -> grasp frame rotations: rows approach, closing, approach x closing."""
    if approaches.shape != closings.shape or approaches.shape[-1:] != (3,):
        raise ValueError(f"axes must be (K, 3), got {approaches.shape} and {closings.shape}")
    bad = (
        (np.abs(np.linalg.norm(approaches, axis=1) - 1) > _AXIS_TOLERANCE)
        | (np.abs(np.linalg.norm(closings, axis=1) - 1) > _AXIS_TOLERANCE)
        | (np.abs(np.einsum("ij,ij->i", approaches, closings)) > _AXIS_TOLERANCE)
    )
    if bad.any():
        raise ValueError(
            f"approach and closing must be unit and orthogonal "
            f"(grasps {np.flatnonzero(bad)[:5].tolist()}...)"
        )
    return np.stack([approaches, closings, cross(approaches, closings)], axis=1)
