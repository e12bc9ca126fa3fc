"""Plane fitting and plane frames.

RANSAC is Open3D's (`segment_plane`, deterministic under its global seed, which we set
from the caller's seed on every call); the winning model is then refined by least squares
on its inliers, as PCL's `setOptimizeCoefficients(true)` does, so the plane does not
depend on which three points RANSAC happened to draw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topgrasp.model import Failed


@dataclass(frozen=True, eq=False)
class PlaneFit:
    """normal : (3,) unit; offset : d with normal . p + d = 0; inliers : (K,) rows of the input."""

    normal: np.ndarray
    offset: float
    inliers: np.ndarray


def fit_plane(points: np.ndarray, threshold: float, iterations: int, seed: int,
              towards: np.ndarray | None = None) -> PlaneFit | Failed:
    """The plane holding most of `points` (N, 3), within `threshold` metres.

    towards : (3,) a point the normal must face (the sensor), so the sign never depends on RANSAC.
    """
    if len(points) < 3:
        return Failed(f"only {len(points)} points, a plane needs 3")
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    o3d.utility.random.seed(int(seed))
    try:
        model, _ = cloud.segment_plane(threshold, 3, int(iterations))
    except RuntimeError as e:  # Open3D raises when every sample was degenerate
        return Failed(f"RANSAC found no plane ({e})")
    normal, offset = _unit(np.asarray(model[:3]), model[3])
    if normal is None:
        return Failed("RANSAC found no plane")
    inliers = np.flatnonzero(np.abs(points @ normal + offset) <= threshold)
    if len(inliers) >= 3:
        normal, offset = _least_squares(points[inliers], normal)
        inliers = np.flatnonzero(np.abs(points @ normal + offset) <= threshold)
    if towards is not None and normal @ towards + offset < 0:
        normal, offset = -normal, -offset
    return PlaneFit(normal, float(offset), inliers)


def _unit(n: np.ndarray, d: float) -> tuple[np.ndarray | None, float]:
    length = float(np.linalg.norm(n))
    if not np.isfinite(length) or length < 1e-12:
        return None, 0.0
    return n / length, float(d) / length


def _least_squares(points: np.ndarray, like: np.ndarray) -> tuple[np.ndarray, float]:
    """Total least squares plane through (K, 3) points, normal signed like `like`."""
    centre = points.mean(axis=0)
    # The smallest right-singular vector of the centred points is the normal.
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    normal = vt[2] if vt[2] @ like >= 0 else -vt[2]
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
