"""denoise: statistical outlier removal (PCL's StatisticalOutlierRemoval, via Open3D)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    enabled: bool = option(False, "run this stage (off in the seed presets)")
    neighbors: int = option(20, "neighbours whose mean distance is compared", low=1)
    std_ratio: float = option(
        2.0, "drop points farther than mean + std_ratio * std", low=0.0, low_open=True
    )


def run(scene, cfg: Config, ctx):
    if not cfg.enabled or len(scene.cloud) <= cfg.neighbors:
        return scene
    import open3d as o3d

    # a copy: Open3D refuses read-only arrays, and the scene's points must not change
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.array(scene.cloud.points)))
    _, kept = cloud.remove_statistical_outlier(cfg.neighbors, cfg.std_ratio)
    return replace(scene, cloud=scene.cloud.take(np.sort(np.asarray(kept, dtype=np.int64))))
