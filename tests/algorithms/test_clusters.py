"""Euclidean clustering: exactly the connected components of the tolerance graph."""

import numpy as np
import pytest
from scipy.sparse import coo_array
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from topgrasp.algorithms.clusters import euclidean_clusters


def all_pairs_components(points, tolerance):
    """The definition, computed the slow way: every pair within the tolerance is an edge."""
    n = len(points)
    pairs = cKDTree(points).query_pairs(tolerance, output_type="ndarray")
    graph = coo_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def as_partition(groups):
    return sorted(tuple(g.tolist()) for g in groups)


@pytest.mark.parametrize("seed", range(12))
def test_same_clusters_as_all_pairs(seed):
    # Random blobs, chains and scattered points at scales around the tolerance, where a
    # shortcut that missed a pair would split or merge something.
    rng = np.random.default_rng(seed)
    parts = [rng.normal(rng.uniform(-0.3, 0.3, 3), rng.uniform(0.005, 0.05), (rng.integers(5, 400), 3))
             for _ in range(rng.integers(1, 8))]
    chain = np.cumsum(rng.normal(0, 0.006, (200, 3)), axis=0)
    points = np.concatenate(parts + [chain, rng.uniform(-0.4, 0.4, (300, 3))])
    tolerance = rng.uniform(0.005, 0.03)
    labels = all_pairs_components(points, tolerance)
    expected = [np.flatnonzero(labels == k) for k in range(labels.max() + 1)]
    got = euclidean_clusters(points, tolerance, 1, len(points))
    assert as_partition(got) == as_partition(expected)


def test_clusters_largest_first_and_size_limits():
    rng = np.random.default_rng(2)
    blobs = [rng.normal(c, 0.01, size=(n, 3)) for c, n in
             [((0, 0, 0), 300), ((0.5, 0, 0), 500), ((0, 0.5, 0), 200)]]
    pts = np.concatenate(blobs + [np.array([[2.0, 2, 2]])])
    groups = euclidean_clusters(pts, 0.05, 10, 10000)
    assert [len(g) for g in groups] == [500, 300, 200]
    assert set(groups[0]) == set(range(300, 800))
    assert euclidean_clusters(pts, 0.05, 250, 400)[0].tolist() == list(range(300))


def test_two_points_exactly_at_the_tolerance_join_and_just_beyond_split():
    pts = np.array([[0.0, 0, 0], [0.01, 0, 0], [0.0201, 0, 0]])
    assert as_partition(euclidean_clusters(pts, 0.01, 1, 10)) == [(0, 1), (2,)]
    assert euclidean_clusters(np.zeros((0, 3)), 0.01, 1, 10) == []
