"""Voxel grids over point sets."""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.columns import column_max, column_min


def voxel_representatives(points, size: float) -> np.ndarray:
    """Sorted rows of (N, 3) points: the first point of each occupied voxel of edge `size`."""
    scaled = points - column_min(points)
    scaled *= 1.0 / size
    cells = scaled.astype(np.int64)  # truncation is floor here: every coordinate is >= 0
    span = column_max(cells) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
    _, first = np.unique(keys, return_index=True)
    kept = np.zeros(len(points), bool)
    kept[first] = True  # rows in file order, without sorting them
    return np.flatnonzero(kept)
