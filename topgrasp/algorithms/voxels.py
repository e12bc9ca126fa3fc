"""Voxel grids over point sets."""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.columns import column_min
from topgrasp.algorithms.sorting import first_rows


def voxel_representatives(points, size: float) -> np.ndarray:
    """Sorted rows of (N, 3) points: the first point of each occupied voxel of edge `size`."""
    lo = column_min(points)
    # column by column: no (N, 3) temporaries
    scaled = [(points[:, j] - lo[j]) * (1.0 / size) for j in range(3)]
    if not max(c.max() for c in scaled) < 2.0**62:
        # no cell number fits an int64 (the reader bounds coordinates; a voxel that small is
        # no voxel): floor in floats, where such points are one cell per distinct value
        _, first = np.unique(np.floor(np.stack(scaled, axis=1)), axis=0, return_index=True)
    else:
        cells = [c.astype(np.int64) for c in scaled]  # truncation is floor: all are >= 0
        span = [c.max() + 1 for c in cells]
        if float(span[0]) * float(span[1]) * float(span[2]) < 2.0**63:
            first = first_rows((cells[0] * span[1] + cells[1]) * span[2] + cells[2])
        else:  # one key a cell would overflow (a scene kilometres across): cells as rows
            _, first = np.unique(np.stack(cells, axis=1), axis=0, return_index=True)
    kept = np.zeros(len(points), bool)
    kept[first] = True  # rows in file order, without sorting them
    return np.flatnonzero(kept)
