"""quality: how good each grasp is, in terms a roboticist trusts (docs/grasp-quality.md).

Section 2's metrics, at the gripper's friction coefficient: two-contact force closure and its
angular margin, the GraspNet friction score (the smallest mu in 0.2 ... 1.2 that closes),
the soft-finger grasp matrix's msv / vew / gii, and the Ferrari-Canny epsilon, with torques
scaled by 1 / (the median extent of the object's bounding box along its principal axes: a
box that turns with the object, so the metrics do too) so that none of them has units.
The report's three 2-D metrics stay available as seed_msv, seed_vew and seed_gii.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.grasp_metrics import characteristic_length, grasp_metrics
from topgrasp.algorithms.seed_metrics import seed_metrics
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    centre_of_mass: str = option(
        "points",
        "the centre the seed metrics' torques are taken about: "
        "the mean of the top surface's 'points' (the report's "
        "PCL variant) or its outline 'polygon' centroid "
        "(alphashape variant)",
        choices=("points", "polygon"),
    )
    cone_edges: int = option(
        4,
        "edges of the linearised friction cones for epsilon (8 is "
        "customary; 4 is 5x faster and within a few % here)",
        low=3,
    )


def run(scene, cfg: Config, ctx):
    mu = ctx.config.gripper.friction

    def one(obj):
        if not obj.grasps:
            return obj
        points = np.take(scene.cloud.points, obj.index, axis=0)
        centre = points.mean(axis=0)
        size = characteristic_length(points - centre)
        com2d = (
            obj.top.centroid2d
            if cfg.centre_of_mass == "points"
            else np.array(obj.top.outline.centroid.coords[0])
        )
        return replace(
            obj,
            grasps=tuple(
                replace(
                    g,
                    metrics={
                        **seed_metrics(g.contacts2d, g.normals2d, com2d),
                        **grasp_metrics(
                            g.contacts, -g.normals, centre, mu, 1.0 / size, edges=cfg.cone_edges
                        ),
                    },
                )
                for g in obj.grasps
            ),
        )

    return replace(scene, objects=tuple(map(one, scene.objects)))
