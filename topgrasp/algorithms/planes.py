"""Plane fitting and plane frames.

RANSAC is our own, in numpy: Open3D's `segment_plane` runs its iterations on several
threads and, despite its global seed, returns different planes from run to run, while
topgrasp promises the same output for the same input and seed. The hypotheses are drawn
at once and scored in chunks on a fixed random subset (the best few then on every point),
until enough have been scored for the best plane's share of the points (adaptive, as
PCL's). The winning model is refined by least squares on its inliers, as PCL's
`setOptimizeCoefficients(true)` does, so the plane does not depend on which three points
happened to be drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topgrasp.algorithms.columns import column_mean, column_minus
from topgrasp.model import Failed


@dataclass(frozen=True, eq=False)
class PlaneFit:
    """normal : (3,) unit; offset : d with normal . p + d = 0; inliers : (K,) rows of the input."""

    normal: np.ndarray
    offset: float
    inliers: np.ndarray


def fit_plane(
    points: np.ndarray,
    threshold: float,
    iterations: int,
    seed: int,
    towards: np.ndarray | None = None,
    axis: np.ndarray | None = None,
    max_angle_deg: float = 90.0,
) -> PlaneFit | Failed:
    """The plane holding most of `points` (N, 3), within `threshold` metres.

    towards : (3,) a point the normal must face (the sensor), so the sign never depends on RANSAC.
    axis, max_angle_deg : only planes whose normal lies within this angle of the (3,) unit
        axis are considered (PCL's SACMODEL_PERPENDICULAR_PLANE), e.g. tops level with a table.
    """
    if len(points) < 3:
        return Failed(f"only {len(points)} points, a plane needs 3")
    min_cos = None if axis is None else np.cos(np.radians(max_angle_deg))
    model = _ransac(points, threshold, iterations, np.random.default_rng(seed), axis, min_cos)
    if model is None:
        return Failed(
            "no three points span a plane"
            + ("" if axis is None else f" within {max_angle_deg:g} deg of the axis")
        )
    normal, offset = model
    inliers = np.flatnonzero(np.abs(points @ normal + offset) <= threshold)
    if len(inliers) >= 3:
        refined = least_squares(np.take(points, inliers, axis=0), normal)
        if axis is None or abs(refined[0] @ axis) >= min_cos:
            normal, offset = refined
        inliers = np.flatnonzero(np.abs(points @ normal + offset) <= threshold)
    if towards is not None and normal @ towards + offset < 0:
        normal, offset = -normal, -offset
    return PlaneFit(normal, float(offset), inliers)


SCORE_SAMPLE = 4096  # points every hypothesis is scored on first
FINALISTS = 8  # hypotheses then scored on every point
SCORE_CHUNK = 128  # hypotheses scored at once: keeps the distance matrix in cache
# Adaptive, as PCL's RANSAC (its probability, 0.99 by default): hypotheses are scored chunk
# by chunk until, given the best plane's share of the points so far, another one drawn from
# three of its inliers is this likely to have been among them; `iterations` bounds them.
# A table holding half the points needs 52; scoring all 1000 took most of the table stage.
CONFIDENCE = 0.999


def _ransac(points, threshold, iterations, rng, axis, min_cos) -> tuple[np.ndarray, float] | None:
    a, b, c = (np.take(points, rng.integers(0, len(points), iterations), axis=0) for _ in range(3))
    normals = np.cross(b - a, c - a)
    length = np.linalg.norm(normals, axis=1)
    good = length > 1e-12
    if axis is not None:
        good &= np.abs(normals @ axis) >= min_cos * np.where(good, length, 1.0)
    if not good.any():
        return None
    normals = normals[good] / length[good, None]
    offsets = -np.einsum("ij,ij->i", normals, a[good])
    sample = (
        points
        if len(points) <= SCORE_SAMPLE
        else np.take(points, rng.choice(len(points), SCORE_SAMPLE, replace=False), axis=0)
    )
    chunks: list[np.ndarray] = []
    for k in range(0, len(normals), SCORE_CHUNK):
        chunks.append(
            _count_within(
                sample, normals[k : k + SCORE_CHUNK], offsets[k : k + SCORE_CHUNK], threshold
            )
        )
        best_share = max(int(c.max()) for c in chunks) / len(sample)
        if k + SCORE_CHUNK >= hypotheses_needed(best_share, CONFIDENCE):
            break
    scores = np.concatenate(chunks)
    finalists = np.argsort(-scores, kind="stable")[:FINALISTS]
    full = [(np.abs(points @ normals[k] + offsets[k]) <= threshold).sum() for k in finalists]
    best = finalists[int(np.argmax(full))]
    return normals[best], float(offsets[best])


def hypotheses_needed(share: float, confidence: float) -> float:
    """How many hypotheses make it `confidence` likely that one was drawn from three inliers
    when `share` of the points lie on the plane: log(1 - confidence) / log(1 - share^3)."""
    if share >= 1.0:
        return 1.0
    hit = share**3
    if hit <= 0.0:
        return float("inf")
    return float(np.log1p(-confidence) / np.log1p(-hit))


def _count_within(points, normals, offsets, threshold) -> np.ndarray:
    """Points within `threshold` of each plane; in place, as the (P, H) distances are large."""
    d = points @ normals.T
    d += offsets
    np.abs(d, out=d)
    # the bools' bytes summed in int32 (at most SCORE_SAMPLE): np.count_nonzero's intp
    # sums down the columns take twice as long
    return (d <= threshold).view(np.uint8).sum(axis=0, dtype=np.int32)


def _unit(n: np.ndarray, d: float) -> tuple[np.ndarray | None, float]:
    length = float(np.linalg.norm(n))
    if not np.isfinite(length) or length < 1e-12:
        return None, 0.0
    return n / length, float(d) / length


def least_squares(points: np.ndarray, like: np.ndarray) -> tuple[np.ndarray, float]:
    """Total least squares plane through (K, 3) points, normal signed like `like`."""
    centre = column_mean(points)
    # The normal is the eigenvector of the smallest eigenvalue of the scatter matrix.
    offsets = column_minus(points, centre)
    # (the 3 x 3 scatter column by column: `offsets.T @ offsets` goes to BLAS's threads;
    # its upper triangle only, as x . y and y . x are the same sums: 0.9 -> 0.55 ms on a
    # table's 130,000 points)
    scatter = np.zeros((3, 3))
    for a in range(3):
        for b in range(a, 3):
            scatter[a, b] = scatter[b, a] = np.einsum("i,i", offsets[:, a], offsets[:, b])
    _, vectors = np.linalg.eigh(scatter)
    normal = vectors[:, 0] if vectors[:, 0] @ like >= 0 else -vectors[:, 0]
    return normal, float(-normal @ centre)


def plane_frame(normal: np.ndarray, origin: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
    """(4, 4) local -> input frame with z = normal, origin given, x = x_hint projected in-plane."""
    z = normal / np.linalg.norm(normal)
    x = x_hint - (x_hint @ z) * z
    if np.linalg.norm(x) < 1e-6:  # x_hint parallel to the normal: any in-plane axis will do
        x = np.eye(3)[np.argmin(np.abs(z))]
        x = x - (x @ z) * z
    x = x / np.linalg.norm(x)
    frame = np.eye(4)
    frame[:3, 0], frame[:3, 1], frame[:3, 2], frame[:3, 3] = x, np.cross(z, x), z, origin
    return frame


def to_plane(points: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """(N, 3) input-frame points -> (N, 2) coordinates in the frame's x-y plane."""
    return (points - frame[:3, 3]) @ frame[:3, :2]


def from_plane(points2d: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """(N, 2) plane coordinates -> (N, 3) input-frame points on the plane."""
    return frame[:3, 3] + points2d @ frame[:3, :2].T


def local_offsets(points2d: np.ndarray, offsets: np.ndarray, queries2d: np.ndarray) -> np.ndarray:
    """How far above the plane the surface lies at each query: (Q,) metres.

    points2d : (K, 2) surface points in the plane's coordinates; offsets : (K,) their signed
    distances to the plane; queries2d : (Q, 2). The offset of the nearest point, so a contact
    on a curved top (a banana) or on a side below it sits on the object, not on the plane.
    """
    from scipy.spatial import cKDTree

    return offsets[cKDTree(points2d).query(queries2d)[1]]
