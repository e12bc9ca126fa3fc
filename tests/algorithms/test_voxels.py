"""voxel_representatives keeps one point a voxel however large the scene (issue 10)."""

from __future__ import annotations

import numpy as np
import pytest

from topgrasp.algorithms.voxels import voxel_representatives


def reference(points: np.ndarray, size: float) -> np.ndarray:
    """The first row of each voxel, by rows of cell numbers (no key to overflow)."""
    cells = np.floor((points - points.min(axis=0)) / size)
    return np.sort(np.unique(cells, axis=0, return_index=True)[1])


@pytest.mark.parametrize("far", [0.0, 1e6, -1e6])
def test_one_point_a_voxel_even_kilometres_apart(far):
    points = np.random.default_rng(0).uniform(0, 0.05, (2000, 3))
    points[:10, :2] += far  # a scene 1000 km across: 3 mm cells overflow one int64 key
    assert np.array_equal(voxel_representatives(points, 0.003), reference(points, 0.003))


def test_cells_whose_one_number_key_would_wrap_stay_apart():
    size = 2.0**-10
    edge = (2**32 - 1) * size  # 2**32 cells along y and z: the key of cell (1, 0, 0) is 2**64
    points = np.array([[0.0, 0, 0], [1.5 * size, 0, 0], [0, edge, 0], [0, 0, edge]])
    assert voxel_representatives(points, size).tolist() == [0, 1, 2, 3]


def test_cells_past_int64_are_cells_of_their_own_without_a_warning():
    points = np.array([[0.0, 0, 0], [1e6, 0, 0], [1e6, 0, 0], [2e6, 1, 0]])
    # 1e-15 m voxels: cell numbers past 2**63 (the cast warned, and wrapped)
    assert voxel_representatives(points, 1e-15).tolist() == [0, 1, 3]
