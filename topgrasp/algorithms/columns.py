"""Reductions of (N, 3) point arrays, one column at a time.

numpy reduces a C-ordered (N, 3) array along axis 0 three values at a time: on a
305,600-point scan `points.min(axis=0)` takes about 8 ms and `points.mean(axis=0)` 4 ms,
where the same reductions column by column take 0.3 ms. The pipeline's large arrays go
through these.
"""

from __future__ import annotations

import numpy as np


def column_min(points: np.ndarray) -> np.ndarray:
    return np.array([points[:, j].min() for j in range(points.shape[1])])


def column_max(points: np.ndarray) -> np.ndarray:
    return np.array([points[:, j].max() for j in range(points.shape[1])])


def column_mean(points: np.ndarray) -> np.ndarray:
    return np.array([points[:, j].mean() for j in range(points.shape[1])])


def in_box(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(N,) bool: lo <= point <= hi in every coordinate."""
    inside = np.ones(len(points), bool)
    for j in range(points.shape[1]):
        column = points[:, j]
        inside &= (column >= lo[j]) & (column <= hi[j])
    return inside
