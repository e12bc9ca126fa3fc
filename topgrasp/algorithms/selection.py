"""Choosing among feasible grasp candidates: one documented score, then non-maximum suppression.

score = (1 - p) quality + p preference, every term in [0, 1], so the score is too:

quality = 0.5 closure + 0.4 centring + 0.1 narrowness:

- closure    = closure margin / (f atan(mu)), at most 1: 0 at the edge of the friction cone
               (candidates outside it are not scored). The margin is the one the quality
               stage reports as `closure_margin_deg`. Margins from f atan(mu) up count in
               full, f = 0.85 on an elongated top and 0.6 on a round or square one (in
               between with its `symmetry`): 4 to 11 degrees below the largest possible
               margin, which is what 1 mm of sensor noise does to the smoothed outline
               normals (2 to 4 degrees) and more. Above it the margins of equally good grasps
               (a round top's diameters, the pinches around a rim) differ by that noise
               alone, which would pick a different one each time; below it closure still
               ranks (a box's grasp 5 degrees off its sides loses to the square one);
- centring   = 1 - (distance from the object's centre to the closing line) / (object radius):
               a grasp through the centre of mass needs no friction to hold the object's
               weight against twisting out of the fingers;
- narrowness = 1 - width / max_opening: a box is held across its narrow side, with room to
               spare in the opening.

The weights favour what makes a grasp hold (closure), then what keeps the load small
(centring); narrowness breaks ties between equally good closing directions (a pinch of a
mug's rim wall must not beat a grasp across the whole mug for being narrow).

preference = 0.8 heading + 0.2 side, a choice among grasps of about equal quality that the
sensor's noise does not change:

- heading = 1 - min(turn, w) / w, turn the angle (sign-free, 0 to 90 degrees) between the
            closing axis and the object's reference direction: in the table's plane, from
            the object's centre towards the middle of the table (the area centroid of the
            convex hull of the table's points, algorithms/grasps.py's `table_middle`; the hull's
            major axis for an object within REFERENCE_MIN of it). Fixed by the
            scene, not by the noise, and carried along when the whole scene moves. w grows
            from 15 degrees (elongated tops: only near-ties move) to 90 (round and square
            tops, where every direction is about as good: the nearest to the reference wins);
- side    = (1 + the grasp centre's offset from the object's centre along the reference
            direction / the object's radius) / 2, clipped to [0, 1]: of two otherwise equal
            grasps (a rim pinch on either side of a bowl) the one facing the table's middle.

p = 0.05 + 0.15 symmetry: 0.05 on elongated tops, less than any difference in quality worth
the name (5 degrees of closure margin, or 5 mm of centring on a 7 cm object), and 0.2 on
round and square ones, where the quality of the candidates differs by noise alone.
symmetry = clip((r - 0.7) / 0.2, 0, 1), r = the square root of the ratio of the top points'
principal variances (minor over major spread): 0 up to 0.7 (a 10 x 7 cm box), 1 from 0.9
on, continuous so that no threshold flips a choice.

Once an object's grasps are chosen by that score, they are all multiplied by how well the
best of them will hold what its contacts promise (`hold`, algorithms/grasps.py), which the
physics study (sim/study.py, README) found the plain score blind to; the choice, which the
sensor's noise must not move, stays the plain score's, and the product ranks one object's
grasps against another's:

hold = (1 - (opening - width) / max_opening) (1 - 0.5 (1 - depth / desired depth)):

- where the object is in its own way below its contacts (a can's shoulder, a banana's
  flanks), the fingers open past it and close on whatever is widest: the contacts scored are
  not the ones that will hold, and the more the opening exceeds them the less they say;
- fingertips that stop short of the depth asked for (above the table, above a part of the
  object in their way) hold on less of the object.
"""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.columns import finite_rows

WEIGHTS = {"closure": 0.5, "centring": 0.4, "narrowness": 0.1}
PREFERENCE = {"heading": 0.8, "side": 0.2}
PREFERENCE_SHARE = (0.05, 0.2)  # p on an elongated and on a symmetric top
FULL_CLOSURE = (0.85, 0.6)  # f on an elongated and on a symmetric top
HEADING_DEG = (15.0, 90.0)  # w on an elongated and on a symmetric top
SYMMETRY_SPREAD = (0.7, 0.9)  # spread ratios r at which symmetry is 0 and 1
REFERENCE_MIN = 0.02  # metres: an object this close to the table's middle takes its major axis


def symmetry(points2d: np.ndarray) -> float:
    """How round or square a top is, 0 (elongated) to 1, from its (K, 2) points: see the
    module docstring."""
    points2d = np.asarray(points2d, float)
    finite = finite_rows(points2d)
    if not finite.all():
        points2d = points2d[finite]
    if len(points2d) < 3:
        return 0.0
    low, high = np.linalg.eigvalsh(np.cov(points2d, rowvar=False))
    if not high > 0:
        return 0.0
    ratio = np.sqrt(max(low, 0.0) / high)
    lo, hi = SYMMETRY_SPREAD
    return float(np.clip((ratio - lo) / (hi - lo), 0.0, 1.0))


def _between(pair: tuple[float, float], s: float) -> float:
    return pair[0] + (pair[1] - pair[0]) * s


def grasp_scores(
    margins: np.ndarray,
    mu: float,
    contacts2d: np.ndarray,
    centre2d: np.ndarray,
    radius: float,
    max_opening: float,
    reference2d: np.ndarray | None = None,
    symmetry: float = 0.0,
) -> np.ndarray:
    """(K,) scores in [0, 1].

    margins     : (K,) closure margins, radians (atan(mu) - the larger contact angle; those
                  below 0 score as 0)
    contacts2d  : (K, 2, 2) the contacts in the top surface's plane
    centre2d    : (2,) the object's centre in that plane; radius : its size, metres
    reference2d : (2,) unit, the object's reference direction in that plane; None: no
                  preference, the score is the quality alone (one grasp, nothing to choose)
    symmetry    : the top's `symmetry`, 0 to 1
    """
    s = float(np.clip(symmetry, 0.0, 1.0))
    full = np.arctan(mu) * _between(FULL_CLOSURE, s)
    closure = np.clip(np.asarray(margins, float) / full, 0.0, 1.0)
    a, b = contacts2d[:, 0], contacts2d[:, 1]
    d = b - a
    length = np.maximum(np.linalg.norm(d, axis=1), 1e-12)
    to_centre = centre2d - a
    off_line = np.abs(d[:, 0] * to_centre[:, 1] - d[:, 1] * to_centre[:, 0]) / length
    radius = max(float(radius), 1e-9)
    centring = np.clip(1.0 - off_line / radius, 0.0, 1.0)
    narrowness = np.clip(1.0 - length / max_opening, 0.0, 1.0)
    quality = (
        WEIGHTS["closure"] * closure
        + WEIGHTS["centring"] * centring
        + WEIGHTS["narrowness"] * narrowness
    )
    if reference2d is None:
        return quality
    r = np.asarray(reference2d, float)
    turn = np.degrees(np.arccos(np.clip(np.abs(d @ r) / length, 0.0, 1.0)))
    window = _between(HEADING_DEG, s)
    heading = 1.0 - np.minimum(turn, window) / window
    side = np.clip(0.5 + 0.5 * ((0.5 * (a + b) - centre2d) @ r) / radius, 0.0, 1.0)
    preference = PREFERENCE["heading"] * heading + PREFERENCE["side"] * side
    p = _between(PREFERENCE_SHARE, s)
    return (1.0 - p) * quality + p * preference


def hold(
    widths: np.ndarray,
    openings: np.ndarray,
    depths: np.ndarray,
    desired_depth: float,
    max_opening: float,
) -> np.ndarray:
    """(K,) the `hold` factor of the module docstring, in [0, 1]: widths, openings (m) and
    fingertip depths (m) of K placed grasps."""
    extra = np.clip((np.asarray(openings) - np.asarray(widths)) / max_opening, 0.0, 1.0)
    short = np.clip(1.0 - np.asarray(depths) / max(desired_depth, 1e-9), 0.0, 1.0)
    return (1.0 - extra) * (1.0 - 0.5 * short)


def non_maximum_suppression(
    scores: np.ndarray,
    centres: np.ndarray,
    closings: np.ndarray,
    distance: float,
    angle_deg: float,
    keep: int,
) -> np.ndarray:
    """Rows of the best grasps, at most `keep`, none two alike (as GraspNet's NMS).

    Two grasps are alike when their centres (K, 3) are within `distance` metres and their
    closing axes (K, 3, unit) within `angle_deg` degrees, sign-free (a parallel-jaw grasp
    and its mirror are the same grasp). Ties go to the lower row, so the result is stable.
    """
    order = np.argsort(-scores, kind="stable")
    cos_limit = np.cos(np.radians(angle_deg))
    chosen: list[int] = []
    for k in order:
        if len(chosen) == keep:
            break
        if chosen:
            near = np.linalg.norm(centres[chosen] - centres[k], axis=1) <= distance
            aligned = np.abs(closings[chosen] @ closings[k]) >= cos_limit
            if np.any(near & aligned):
                continue
        chosen.append(int(k))
    return np.array(chosen, dtype=np.int64)
