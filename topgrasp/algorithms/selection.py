"""Choosing among feasible grasp candidates: one documented score, then non-maximum suppression.

score = 0.5 closure + 0.4 centring + 0.1 narrowness, each term in [0, 1]:

- closure    = closure margin / atan(mu): 1 when both normals lie along the closing line,
               0 at the edge of the friction cone (candidates outside it are not scored);
- centring   = 1 - (distance from the object's centre to the closing line) / (object radius):
               a grasp through the centre of mass needs no friction to hold the object's
               weight against twisting out of the fingers;
- narrowness = 1 - width / max_opening: a box is held across its narrow side, with room to
               spare in the opening.

The weights favour what makes a grasp hold (closure), then what keeps the load small
(centring); narrowness breaks ties between equally good closing directions (a pinch of a
mug's rim wall must not beat a grasp across the whole mug for being narrow).
"""

from __future__ import annotations

import numpy as np

WEIGHTS = {"closure": 0.5, "centring": 0.4, "narrowness": 0.1}


def grasp_scores(margins: np.ndarray, mu: float, contacts2d: np.ndarray, centre2d: np.ndarray,
                 radius: float, max_opening: float) -> np.ndarray:
    """(K,) scores in [0, 1].

    margins    : (K,) closure margins, radians (atan(mu) - the larger contact angle)
    contacts2d : (K, 2, 2) the contacts in the top surface's plane
    centre2d   : (2,) the object's centre in that plane; radius : its size, metres
    """
    closure = np.clip(margins / np.arctan(mu), 0.0, 1.0)
    a, b = contacts2d[:, 0], contacts2d[:, 1]
    d = b - a
    length = np.maximum(np.linalg.norm(d, axis=1), 1e-12)
    to_centre = centre2d - a
    off_line = np.abs(d[:, 0] * to_centre[:, 1] - d[:, 1] * to_centre[:, 0]) / length
    centring = np.clip(1.0 - off_line / max(radius, 1e-9), 0.0, 1.0)
    narrowness = np.clip(1.0 - length / max_opening, 0.0, 1.0)
    return (WEIGHTS["closure"] * closure + WEIGHTS["centring"] * centring
            + WEIGHTS["narrowness"] * narrowness)


def non_maximum_suppression(scores: np.ndarray, centres: np.ndarray, closings: np.ndarray,
                            distance: float, angle_deg: float, keep: int) -> np.ndarray:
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
