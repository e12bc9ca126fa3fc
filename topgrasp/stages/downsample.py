"""downsample: a voxel grid that keeps one measured point per occupied voxel.

Keeping a real point (the first one in file order) rather than the voxel's mean keeps every
row traceable to the original file, so evaluation can map results back to all points.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from topgrasp.algorithms.voxels import voxel_representatives
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    enabled: bool = option(True, "run this stage (off in the seed presets)")
    voxel_size: float = option(0.003, "edge of a voxel, metres", low=0.0, low_open=True)


def run(scene, cfg: Config, ctx):
    if not cfg.enabled:
        return scene
    if len(scene.cloud) == 0:
        return replace(scene, voxel_size=cfg.voxel_size)
    return replace(
        scene,
        voxel_size=cfg.voxel_size,
        cloud=scene.cloud.take(voxel_representatives(scene.cloud.points, cfg.voxel_size)),
    )
