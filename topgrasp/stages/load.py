"""load: read a PLY or PCD file into the scene, organized grid, NaNs, colours and labels kept."""

from __future__ import annotations

from dataclasses import dataclass, replace

from topgrasp.io.clouds import read_cloud
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    scale: float = option(
        1.0, "factor that turns the file's units into metres (0.001 for mm)", low=0.0, low_open=True
    )


def run(scene, cfg: Config, ctx):
    loaded = read_cloud(scene.source.path)
    return replace(scene, source=loaded.source, cloud=scaled(loaded.cloud, cfg))


def scaled(cloud, cfg: Config):
    """`cloud` in metres (the Python API's arrays take the same option as files)."""
    return cloud if cfg.scale == 1.0 else replace(cloud, points=cloud.points * cfg.scale)
