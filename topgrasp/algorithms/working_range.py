"""The points in a sensor's working range: finite, between two depths, near enough."""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.columns import finite_rows


def in_working_range(
    points: np.ndarray, z_min: float, z_max: float, max_distance: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """(N,) bool each: the finite rows of (N, 3) `points`, and those with z_min <= z <= z_max
    and (unless `max_distance` is None) at most `max_distance` from the origin (the sensor)."""
    finite = finite_rows(points)
    z = points[:, 2]
    with np.errstate(invalid="ignore"):  # NaN: no warning, and outside any range
        keep = (z >= z_min) & (z <= z_max)
        keep &= finite
        if max_distance is not None:
            keep &= np.einsum("ij,ij->i", points, points) <= max_distance**2
    return finite, keep
