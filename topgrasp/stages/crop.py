"""crop: keep the points in the working range of the sensor; drop non-finite points."""

from __future__ import annotations

from dataclasses import dataclass, replace

from topgrasp.algorithms.diagnostics import crop_share
from topgrasp.algorithms.working_range import in_working_range
from topgrasp.errors import ConfigError
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    z_min: float = option(0.0, "smallest z kept, metres, input frame (the report: 0)")
    z_max: float = option(1.5, "largest z kept, metres, input frame (the report: 1.0)")
    max_distance: float | None = option(
        None,
        "largest distance from the sensor kept, metres (null: no limit)",
        low=0.0,
        low_open=True,
    )

    def __post_init__(self):
        if self.z_min >= self.z_max:
            raise ConfigError(
                f"'z_min' must be below 'z_max'; got {self.z_min!r} >= {self.z_max!r}"
            )


def run(scene, cfg: Config, ctx):
    p = scene.cloud.points
    finite, keep = in_working_range(p, cfg.z_min, cfg.z_max, cfg.max_distance)
    # None when nothing is kept: the no_points status says it already.
    share = keep.any() and crop_share(int(finite.sum()), int(keep.sum()), describe(cfg))
    scene = replace(
        scene,
        cloud=scene.cloud.take(keep),
        beyond=p[finite & ~keep],
        warnings=scene.warnings + ((share,) if share else ()),
    )
    if not keep.any():
        return replace(
            scene, status=f"no_points: no finite point with {cfg.z_min} <= z <= {cfg.z_max}"
        )
    return scene


def describe(cfg: Config) -> str:
    """The range kept, as the warnings name it."""
    limit = "" if cfg.max_distance is None else f", within {cfg.max_distance:g} m"
    return f"{cfg.z_min:g} <= z <= {cfg.z_max:g} m{limit}"
