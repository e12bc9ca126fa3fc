"""Voxel grids over point sets."""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.columns import column_max, column_min


def voxel_representatives(points, size: float) -> np.ndarray:
    """Sorted rows of (N, 3) points: the first point of each occupied voxel of edge `size`."""
    scaled = points - column_min(points)
    scaled *= 1.0 / size
    if not column_max(scaled).max() < 2.0**62:
        # no cell number fits an int64 (the reader bounds coordinates; a voxel that small is
        # no voxel): floor in floats, where such points are one cell per distinct value
        cells = np.floor(scaled)
        _, first = np.unique(cells, axis=0, return_index=True)
    else:
        cells = scaled.astype(np.int64)  # truncation is floor here: every coordinate is >= 0
        span = column_max(cells) + 1
        if float(span[0]) * float(span[1]) * float(span[2]) < 2.0**63:
            keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
            _, first = np.unique(keys, return_index=True)
        else:  # one key a cell would overflow (a scene kilometres across): cells as rows
            _, first = np.unique(cells, axis=0, return_index=True)
    kept = np.zeros(len(points), bool)
    kept[first] = True  # rows in file order, without sorting them
    return np.flatnonzero(kept)
