"""downsample: a voxel grid that keeps one measured point per occupied voxel.

Keeping a real point (the first one in file order) rather than the voxel's mean keeps every
row traceable to the original file, so evaluation can map results back to all points.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.columns import column_max, column_min

from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    enabled: bool = option(True, "run this stage (off in the seed presets)")
    voxel_size: float = option(0.003, "edge of a voxel, metres", low=0.0, low_open=True)


def run(scene, cfg: Config, ctx):
    if not cfg.enabled or len(scene.cloud) == 0:
        return scene
    return replace(scene, cloud=scene.cloud.take(voxel_representatives(scene.cloud.points,
                                                                       cfg.voxel_size)))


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
