"""hull: the 2-D outline of each top surface, holes kept (a bowl's rim is an annulus)."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from topgrasp.algorithms.hull import BACKENDS, outline
from topgrasp.errors import ConfigError
from topgrasp.options import option
from topgrasp.parallel import map_objects


@dataclass(frozen=True)
class Config:
    backend: str = option(
        "pcl",
        "'alphashape' (the library, as the report used it), 'pcl' "
        "(PCL's ConcaveHull), 'concave' (shapely's concave_hull) or "
        "'convex'",
        choices=BACKENDS,
    )
    radius: float = option(
        0.006,
        "for 'pcl': the largest circumradius of a kept triangle "
        "(PCL's alpha), metres (the report: 0.1)",
        low=0.0,
        low_open=True,
    )
    alpha: float = option(
        0.006,
        "for 'alphashape': the library's alpha, 1/m, where 0.01 is "
        "practically convex (the report: 0.01)",
        low=0.0,
        low_open=True,
    )
    ratio: float = option(
        0.3, "for 'concave': shapely's ratio (0 = most concave, 1 = convex)", low=0.0, high=1.0
    )

    def __post_init__(self):
        # `alpha` was the pcl backend's radius until it got a key of its own: a config that
        # still sets it for pcl would otherwise change nothing, without a word.
        default = next(f.default for f in fields(self) if f.name == "alpha")
        if self.backend == "pcl" and self.alpha != default:
            raise ConfigError(
                f"'alpha' is the alphashape backend's (1/m); the pcl backend's "
                f"circumradius is 'radius' (got alpha {self.alpha!r})"
            )


def run(scene, cfg: Config, ctx):
    def one(obj):
        if obj.top is None:
            return obj
        shape = outline(
            obj.top.points2d, cfg.backend, radius=cfg.radius, alpha=cfg.alpha, ratio=cfg.ratio
        )
        if not shape:
            return replace(obj, status=f"no_outline: {shape.reason}")
        return replace(obj, top=replace(obj.top, outline=shape))

    # The alphashape library is pure Python (threads gain nothing), and its warnings are
    # silenced with warnings.catch_warnings, which threads would race on: it runs serially.
    each = map if cfg.backend == "alphashape" else map_objects
    return replace(scene, objects=tuple(each(one, scene.objects)))
