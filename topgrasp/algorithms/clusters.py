"""Euclidean cluster extraction (PCL's EuclideanClusterExtraction)."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_array
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def euclidean_clusters(points: np.ndarray, tolerance: float, min_points: int,
                       max_points: int) -> list[np.ndarray]:
    """Groups of (N, 3) points connected by gaps of at most `tolerance` metres.

    Returns the rows of each cluster with min_points <= size <= max_points, sorted, largest
    cluster first (ties by first row), so object ids do not depend on library internals.
    """
    n = len(points)
    if n == 0:
        return []
    # The clusters are the connected components of the graph joining points closer than
    # `tolerance`: scipy does this as fast as Open3D's DBSCAN, without importing Open3D
    # (about half a second of every command's start-up).
    pairs = cKDTree(points).query_pairs(tolerance, output_type="ndarray")
    graph = coo_array((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    order = np.argsort(labels, kind="stable")
    starts = np.flatnonzero(np.diff(labels[order], prepend=-1))
    groups = np.split(order, starts[1:])
    kept = [g for g in groups if min_points <= len(g) <= max_points]
    kept.sort(key=lambda g: (-len(g), g[0]))
    return kept
