"""Euclidean cluster extraction (PCL's EuclideanClusterExtraction), exact and fast.

The clusters are the connected components of the graph that joins points closer than the
tolerance. Listing every such pair (a million on a 640x480 scan at 1.5 cm) is what makes
PCL's and a naive scipy version slow, and most pairs are redundant. So:

1. Points are binned into cubic cells of edge tolerance / sqrt(3): any two points in one
   cell are within the tolerance, so each cell is connected.
2. Cells whose first points lie within the tolerance are connected too (those two points
   are a witness). Their connected components are groups of cells that certainly belong
   to one cluster each.
3. Two groups belong to one cluster exactly when some point of one lies within the
   tolerance of some point of the other; only groups whose bounding boxes come that close
   are checked, with a k-d tree, and joined by union-find.

The result is exactly the components of the full graph, from a few thousand cells instead
of a million pairs.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_array
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from topgrasp.algorithms.columns import column_min


def euclidean_clusters(points: np.ndarray, tolerance: float, min_points: int,
                       max_points: int) -> list[np.ndarray]:
    """Groups of (N, 3) points connected by gaps of at most `tolerance` metres.

    Returns the rows of each cluster with min_points <= size <= max_points, sorted, largest
    cluster first (ties by first row), so object ids do not depend on library internals.
    """
    if len(points) == 0:
        return []
    cells = np.floor((points - column_min(points)) * (np.sqrt(3.0) / tolerance)).astype(np.int64)
    _, first, cell_of = np.unique(cells, axis=0, return_index=True, return_inverse=True)
    part = _components(len(first), cKDTree(points[first]).query_pairs(tolerance,
                                                                         output_type="ndarray"))
    labels = _join_close_groups(points, part[cell_of.ravel()], tolerance)
    kept = [g for g in _groups(labels) if min_points <= len(g) <= max_points]
    kept.sort(key=lambda g: (-len(g), g[0]))
    return kept


def _components(n: int, pairs: np.ndarray) -> np.ndarray:
    graph = coo_array((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _groups(labels: np.ndarray) -> list[np.ndarray]:
    """Sorted rows of each label."""
    order = np.argsort(labels, kind="stable")
    starts = np.flatnonzero(np.diff(labels[order], prepend=-1))
    return np.split(order, starts[1:])


def _join_close_groups(points, labels, tolerance) -> np.ndarray:
    """Labels with every two groups that have a pair of points within `tolerance` merged."""
    groups = _groups(labels)
    if len(groups) == 1:
        return labels
    lo = np.array([points[g].min(axis=0) for g in groups])
    hi = np.array([points[g].max(axis=0) for g in groups])
    gap = np.maximum(0.0, np.maximum(lo[:, None] - hi[None], lo[None] - hi[:, None]))
    near = np.triu((gap ** 2).sum(axis=2) <= tolerance ** 2, k=1)
    parent = np.arange(len(groups))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    trees: dict[int, cKDTree] = {}
    for i, j in zip(*np.nonzero(near)):
        ri, rj = root(i), root(j)
        if ri == rj:
            continue
        big, small = (i, j) if len(groups[i]) >= len(groups[j]) else (j, i)
        if big not in trees:
            trees[big] = cKDTree(points[groups[big]])
        distance, _ = trees[big].query(points[groups[small]], distance_upper_bound=tolerance)
        if np.isfinite(distance).any():
            parent[ri] = rj
    roots = np.array([root(i) for i in range(len(groups))])
    out = np.empty_like(labels)
    for g, r in zip(groups, roots):
        out[g] = r
    return out
