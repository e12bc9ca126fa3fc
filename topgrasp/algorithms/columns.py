"""Reductions and products of (N, 3) point arrays, one column at a time.

numpy reduces a C-ordered (N, 3) array along axis 0 three values at a time: on a
305,600-point scan `points.min(axis=0)` takes about 8 ms and `points.mean(axis=0)` 4 ms,
where the same reductions column by column take 0.3 ms. It broadcasts a (3,) vector over
the rows three values at a time too: `points - centre` on 130,000 points takes 1 ms, column
by column 0.35 ms. And `points @ axes` hands a tall, thin product to BLAS, whose threads
fight other processes for the cores: on a busy machine it took 10 times as long as the same
sums column by column. The pipeline's large arrays go through these.
"""

from __future__ import annotations

import numpy as np


def column_min(points: np.ndarray) -> np.ndarray:
    return np.array([points[:, j].min() for j in range(points.shape[1])])


def column_max(points: np.ndarray) -> np.ndarray:
    return np.array([points[:, j].max() for j in range(points.shape[1])])


def column_mean(points: np.ndarray) -> np.ndarray:
    return np.array([points[:, j].mean() for j in range(points.shape[1])])


def column_minus(points: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """(N, k) points - (k,) vector (the same numbers as numpy's broadcast)."""
    out = np.empty_like(points)
    for j in range(points.shape[1]):
        np.subtract(points[:, j], vector[j], out=out[:, j])
    return out


def finite_rows(points: np.ndarray) -> np.ndarray:
    """(N,) bool: the rows of (N, k) points whose coordinates are all finite (numpy's
    `np.isfinite(points).all(axis=1)` takes 7 times as long: 4.6 ms on a 640x480 scan)."""
    finite = np.isfinite(points[:, 0])
    for j in range(1, points.shape[1]):
        finite &= np.isfinite(points[:, j])
    return finite


def row_norms(points: np.ndarray) -> np.ndarray:
    """(N,) lengths of (N, 3) vectors, summed (x² + y²) + z² as np.linalg.norm(axis=1) and
    cKDTree sum them, column by column (3 times as fast as np.linalg.norm)."""
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    return np.sqrt(x * x + y * y + z * z)


def in_box(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(N,) bool: lo <= point <= hi in every coordinate."""
    inside = np.ones(len(points), bool)
    for j in range(points.shape[1]):
        column = points[:, j]
        inside &= (column >= lo[j]) & (column <= hi[j])
    return inside


def in_frame(points: np.ndarray, frame: np.ndarray, axes: int = 2) -> np.ndarray:
    """(N, axes) coordinates of (N, 3) points along the first `axes` axes of a (4, 4) frame
    (local -> input), from its origin."""
    origin = frame[:3, 3]
    x, y, z = (points[:, j] - origin[j] for j in range(3))  # once for all the axes
    out = np.empty((len(points), axes))
    for k in range(axes):
        axis = frame[:3, k]
        along = x * axis[0]
        along += y * axis[1]
        along += z * axis[2]
        out[:, k] = along
    return out
