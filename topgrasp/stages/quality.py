"""quality: the report's three grasp-matrix metrics (docs/grasp-quality.md section 1)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.seed_metrics import seed_metrics
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    centre_of_mass: str = option("points", "the centre the torques are taken about: the mean of "
                                           "the top surface's 'points' (the report's PCL variant) "
                                           "or its outline 'polygon' centroid (alphashape variant)",
                                 choices=("points", "polygon"))


def run(scene, cfg: Config, ctx):
    objects = []
    for obj in scene.objects:
        if not obj.grasps:
            objects.append(obj)
            continue
        com = (obj.top.centroid2d if cfg.centre_of_mass == "points"
               else np.array(obj.top.outline.centroid.coords[0]))
        grasps = tuple(replace(g, metrics={**g.metrics,
                                           **seed_metrics(g.contacts2d, g.normals2d, com)})
                       for g in obj.grasps)
        objects.append(replace(obj, grasps=grasps))
    return replace(scene, objects=tuple(objects))
