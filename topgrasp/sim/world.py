"""A table-top scene and a parallel-jaw gripper as a MuJoCo model (MJCF text).

Frames: WORLD (z up, the table top at z = 0, metres), as in topgrasp synth's sidecars. The
hand's frame is the grasp frame of algorithms/collision.py: x the approach, y the closing
axis, z their cross product, origin the grasp centre; its three boxes are that module's
`gripper_boxes`, so the simulated hand is the one the geometric checks used.

Every object is a free rigid body made of its convex pieces (`Shape.parts`; MuJoCo collides
the convex hull of each mesh), the table a fixed box. The hand is a free body welded to a
mocap body, which the trial moves (approach, lift, shake); its two fingers slide along the
closing axis, coupled like a real parallel gripper's, each pushed by a motor.

This module only writes text: it imports neither mujoco nor anything heavy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from topgrasp.algorithms.collision import GripperSizes, gripper_boxes
from topgrasp.simulation import Simulation

#: kg/m^3 by kind of object; the rest take Simulation.density. Cans and bottles are full,
#: bowls and mugs are ceramic walls, fruit is about water.
DENSITIES = {"can": 800.0, "bowl": 2400.0, "mug": 2400.0, "banana": 950.0}

#: Names the trial looks bodies, joints and actuators up by.
HAND, MOCAP, FINGERS = "hand", "hand_target", ("finger0", "finger1")


@dataclass(frozen=True)
class Body:
    """One rigid object: where it stands and its convex pieces.

    name   : unique within the scene
    kind   : its synth type (box, can, bowl, ...), which picks its density
    pose   : (4, 4) object -> world
    parts  : (k_i, 3) object-frame points each, the convex pieces of its solid
    fixed  : it does not move (a robot arm hanging over the table, furniture)
    """

    name: str
    kind: str
    pose: np.ndarray
    parts: tuple[np.ndarray, ...]
    fixed: bool = False


def _floats(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def model_xml(
    bodies: Sequence[Body],
    gripper: GripperSizes,
    friction: float,
    settings: Simulation,
    table_size: tuple[float, float] = (2.0, 2.0),
) -> str:
    """The MJCF of `bodies` on a table with the gripper's hand, its fingers opened to the
    gripper's `max_opening`, their tips at the hand frame's origin.

    The hand starts at the world origin; the trial places it (mocap and free joint) and
    opens the fingers as each grasp needs.
    Finger-object contacts use the fingers' `friction` (their geoms win the priority),
    object-object and object-table ones `settings.object_friction`.
    """
    boxes = gripper_boxes(gripper, gripper.max_opening, 0.0)
    assets, objects = [], []
    for b in bodies:
        density = DENSITIES.get(b.kind, settings.density)
        geoms = []
        for i, part in enumerate(b.parts):
            mesh = f"{b.name}_{i}"
            assets.append(f'<mesh name="{mesh}" vertex="{_floats(part)}"/>')
            geoms.append(f'<geom type="mesh" mesh="{mesh}" density="{density:g}"/>')
        objects.append(
            f'<body name="{b.name}" pos="{_floats(b.pose[:3, 3])}" '
            f'xyaxes="{_floats(b.pose[:3, :2].T)}">{"" if b.fixed else "<freejoint/>"}'
            f"{''.join(geoms)}</body>"
        )
    half = [(hi - lo) / 2.0 for lo, hi in boxes]
    centre = [(hi + lo) / 2.0 for lo, hi in boxes]
    # each finger closes at most to the gripper's narrowest opening
    travel = (gripper.max_opening - gripper.min_opening) / 2.0
    finger = (
        '<body name="{name}" pos="{pos}" gravcomp="1">'
        '<joint name="{name}" type="slide" axis="0 {sign} 0" range="0 {travel:.9g}" '
        'damping="{damping:g}" armature="0.01" solreflimit="0.002 1" '
        'solimplimit="0.99 0.999 0.001"/>'
        '<geom type="box" size="{size}" priority="1" friction="{mu:g} 0.005 0.0001" '
        'density="2000" rgba="0.3 0.3 0.35 1"/></body>'
    )
    fingers = "".join(
        finger.format(
            name=FINGERS[k],
            pos=_floats(centre[k]),
            sign=1 if k == 0 else -1,  # both close towards the middle
            travel=travel,
            damping=settings.finger_damping,
            size=_floats(half[k]),
            mu=friction,
        )
        for k in (0, 1)
    )
    mu = settings.object_friction
    tx, ty = table_size
    return f"""<mujoco model="topgrasp">
<compiler angle="radian"/>
<option timestep="{settings.timestep:g}" integrator="implicitfast" cone="elliptic"
 impratio="10" noslip_iterations="{settings.noslip_iterations:d}"/>
<default><geom friction="{mu:g} 0.005 0.0001" condim="4" solref="0.004 1"
 solimp="0.95 0.99 0.001"/></default>
<asset>{"".join(assets)}</asset>
<worldbody>
<geom name="table" type="box" size="{tx / 2:g} {ty / 2:g} 0.02" pos="0 0 -0.02"/>
{"".join(objects)}
<body name="{MOCAP}" mocap="true"/>
<body name="{HAND}" gravcomp="1"><freejoint/>
<geom type="box" size="{_floats(half[2])}" pos="{_floats(centre[2])}" density="1000"
 rgba="0.5 0.5 0.55 1"/>{fingers}</body>
</worldbody>
<equality>
<weld body1="{MOCAP}" body2="{HAND}" solref="0.005 1"/>
<joint joint1="{FINGERS[0]}" joint2="{FINGERS[1]}"/>
</equality>
<actuator>
<motor name="{FINGERS[0]}" joint="{FINGERS[0]}" ctrlrange="0 1000"/>
<motor name="{FINGERS[1]}" joint="{FINGERS[1]}" ctrlrange="0 1000"/>
</actuator>
</mujoco>"""
