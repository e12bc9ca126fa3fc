"""Euclidean cluster extraction (PCL's EuclideanClusterExtraction)."""

from __future__ import annotations

import numpy as np


def euclidean_clusters(points: np.ndarray, tolerance: float, min_points: int,
                       max_points: int) -> list[np.ndarray]:
    """Groups of (N, 3) points connected by gaps of at most `tolerance` metres.

    Returns the rows of each cluster with min_points <= size <= max_points, sorted, largest
    cluster first (ties by first row), so object ids do not depend on library internals.
    """
    if len(points) == 0:
        return []
    import open3d as o3d

    # DBSCAN with min_points = 1 makes every point a core point, so its clusters are exactly
    # the connected components of the tolerance graph: Euclidean clustering.
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    labels = np.asarray(cloud.cluster_dbscan(eps=tolerance, min_points=1))
    order = np.argsort(labels, kind="stable")
    starts = np.flatnonzero(np.diff(labels[order], prepend=-2))
    groups = np.split(order, starts[1:])
    kept = [g for g in groups if min_points <= len(g) <= max_points]
    kept.sort(key=lambda g: (-len(g), g[0]))
    return kept
