"""Voxel grids over point sets."""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.columns import column_min
from topgrasp.algorithms.sorting import first_rows


def voxel_representatives(points, size: float) -> np.ndarray:
    """Sorted rows of (N, 3) points: the first point of each occupied voxel of edge `size`."""
    lo = column_min(points)
    # column by column: no (N, 3) temporaries; truncation is floor here, as all are >= 0
    cells = [((points[:, j] - lo[j]) * (1.0 / size)).astype(np.int64) for j in range(3)]
    span = [c.max() + 1 for c in cells]
    keys = (cells[0] * span[1] + cells[1]) * span[2] + cells[2]
    kept = np.zeros(len(points), bool)
    kept[first_rows(keys)] = True  # rows in file order, without sorting them
    return np.flatnonzero(kept)
