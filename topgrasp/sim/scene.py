"""A scan's grasps tried on its ground truth: the sidecar's objects as rigid bodies.

A sidecar (`<stem>.gt.json`, which topgrasp synth writes) names every object's kind,
parameters and pose in the WORLD frame (z up, table top at z = 0), and the camera's pose;
the scan's points, and so its grasps, are in the camera's frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from topgrasp.errors import InputError
from topgrasp.sim.trial import Outcome, Trials
from topgrasp.sim.world import Body, model_xml
from topgrasp.simulation import Simulation


@dataclass(frozen=True)
class Attempt:
    """One grasp to try: its pose (4, 4) in the scan's frame (columns approach, closing,
    their cross product, centre), the opening (m) the fingers start from, and how deep (m)
    the fingertips reach below the centre."""

    pose: np.ndarray
    opening: float
    depth: float


class Truth:
    """The sidecar's objects rebuilt (synth's Shapes), the camera -> world transform, and the
    objects' kinds."""

    def __init__(self, sidecar: dict, where: str = "ground truth"):
        from topgrasp.synth.shapes import from_ground_truth

        try:
            self.camera = np.asarray(sidecar["camera"]["pose"]["matrix"], float).reshape(4, 4)
            self.objects = [from_ground_truth(o) for o in sidecar["objects"]]
            self.fixed = [from_ground_truth(o) for o in sidecar.get("distractors") or ()]
            size = sidecar.get("table", {}).get("size") or (2.0, 2.0)
        except (KeyError, TypeError, ValueError) as e:
            raise InputError(
                f"{where}: not a ground-truth sidecar with objects and a camera "
                f"pose ({type(e).__name__}: {e})"
            ) from None
        self.table_size = (float(size[0]), float(size[1]))
        self.kinds = [o.type for o in self.objects]
        self.names = [o.name for o in self.objects]
        self._footprints = [o.footprint() for o in self.objects]

    def bodies(self) -> list[Body]:
        free = [Body(f"object{k}", s.type, s.pose, s.parts) for k, s in enumerate(self.objects)]
        fixed = [
            Body(f"fixed{k}", s.type, s.pose, s.parts, fixed=True) for k, s in enumerate(self.fixed)
        ]
        return free + fixed

    def body_name(self, body: str, target: int) -> str:
        """What the model's body `body` is, in the truth's words: "table", "itself" (object
        `target`), or an object's or a fixed thing's name."""
        if body == "world":
            return "table"
        if body.startswith("object"):
            k = int(body.removeprefix("object"))
            return "itself" if k == target else self.names[k]
        return self.fixed[int(body.removeprefix("fixed"))].name

    def to_world(self, pose: np.ndarray) -> np.ndarray:
        return self.camera @ np.asarray(pose, float)

    def owner(self, centre_world: np.ndarray) -> int:
        """The object a grasp centred at `centre_world` (3,) takes: the one whose footprint is
        nearest in x, y, then whose top is nearest in height (a box on a book)."""
        from shapely import Point

        point = Point(centre_world[:2])
        cost = [
            f.distance(point) + abs(s.top_z - centre_world[2])
            for f, s in zip(self._footprints, self.objects)
        ]
        return int(np.argmin(cost))


def simulate(
    truth: Truth,
    attempts: Sequence[Attempt],
    gripper,
    settings: Simulation,
) -> list[tuple[int, Outcome]]:
    """Each attempt tried on the object it takes: (its index in truth.objects, the outcome)."""
    if not truth.objects:
        return []
    bodies = truth.bodies()
    trials = Trials(
        model_xml(bodies, gripper, gripper.friction, settings, truth.table_size),
        [b.name for b in bodies if not b.fixed],
        settings,
        gripper,
    )
    out = []
    for a in attempts:
        pose = truth.to_world(a.pose)
        target = truth.owner(pose[:3, 3])
        out.append((target, trials.run(target, pose, a.opening, a.depth)))
    return out
