"""The simulator checked against itself: grasps that must hold hold, grasps that must fail
fail, for the reason they must."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("mujoco")

from topgrasp.gripper import Gripper  # noqa: E402
from topgrasp.sim.trial import Trials  # noqa: E402
from topgrasp.sim.world import Body, model_xml  # noqa: E402
from topgrasp.simulation import Simulation  # noqa: E402
from topgrasp.synth import shapes as S  # noqa: E402

DEPTH = 0.02  # fingertips this far below the top, as the grasp stage's default


def top_grasp(top: float, closing, centre=(0.0, 0.0)) -> np.ndarray:
    """The grasp frame of a top grasp at height `top`: approach straight down."""
    approach = np.array([0.0, 0.0, -1.0])
    closing = np.asarray([*closing, 0.0], float)
    closing /= np.linalg.norm(closing)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = approach, closing, np.cross(approach, closing)
    pose[:3, 3] = [*centre, top]
    return pose


def attempt(shape, closing, width, *, gripper=Gripper(), settings=Simulation(), centre=(0, 0)):
    """One trial of a top grasp on `shape` standing alone at the origin, the fingers opened
    2 mm wider than `width` on each side (the grasp stage's clearance)."""
    body = Body("object", shape.type, shape.pose, shape.parts)
    trials = Trials(
        model_xml([body], gripper, gripper.friction, settings), ["object"], settings, gripper
    )
    pose = top_grasp(shape.top_height, closing, centre)
    return trials.run(0, pose, width + 0.004, DEPTH)


def test_a_centred_grasp_across_a_boxs_narrow_side_holds():
    out = attempt(S.box(0.05, 0.08, 0.10), (1, 0), 0.05)
    assert out.held and out.reason is None
    assert out.moved_mm < 2.0 and out.turned_deg < 2.0


def test_a_grasp_across_a_cylinders_diameter_holds():
    out = attempt(S.cylinder(0.03, 0.12), (0, 1), 0.06)
    assert out.held and out.moved_mm < 2.0


def test_a_grasp_across_a_cans_lid_holds():
    can = S.can()
    out = attempt(can, (1, 1), 2 * can.params["lid_radius"])
    assert out.held


def test_a_box_too_heavy_for_the_fingers_friction_slips():
    # 0.54 kg; at mu = 0.1 two fingers of 20 N carry 4 N: it cannot be lifted
    heavy = S.box(0.06, 0.06, 0.10)
    settings = Simulation(density=1500.0)
    held = attempt(heavy, (1, 0), 0.06, settings=settings)
    slipped = attempt(heavy, (1, 0), 0.06, gripper=Gripper(friction=0.1), settings=settings)
    assert held.held
    assert not slipped.held and slipped.reason == "slipped" and slipped.phase == "lift"


def test_closing_along_a_boxs_diagonal_turns_it_in_the_fingers():
    # Edge to edge, the contacts hold only while the closing line stays inside both edges'
    # friction cones (5.7 degrees at mu = 0.1); no real closing is exact: 10 degrees off the
    # diagonal the box turns in the fingers before they close.
    square = S.box(0.05, 0.05, 0.06)
    a = np.radians(55.0)
    out = attempt(square, (np.cos(a), np.sin(a)), 0.05 * np.sqrt(2), gripper=Gripper(friction=0.1))
    assert not out.held and out.reason == "pushed" and out.phase == "close"
    assert out.pushed_deg > Simulation().pushed_deg


def test_a_grasp_off_the_objects_edge_closes_on_nothing():
    # centred 6 cm beside a box 8 cm long: the 2 cm fingers pass beside it
    out = attempt(S.box(0.05, 0.08, 0.10), (1, 0), 0.05, centre=(0.0, 0.06))
    assert not out.held and out.reason == "missed" and out.phase == "close"


def test_a_wall_thinner_than_the_fingers_close_to_is_missed():
    plate = S.box(0.004, 0.08, 0.06)  # a 4 mm wall; the fingers stop 10 mm apart
    assert attempt(plate, (1, 0), 0.004).held
    out = attempt(plate, (1, 0), 0.004, gripper=Gripper(min_opening=0.01))
    assert not out.held and out.reason == "missed"


def test_an_object_wider_than_the_opening_is_hit_on_the_way_in():
    out = attempt(S.box(0.10, 0.06, 0.05), (1, 0), 0.10)  # the fingers open to 8.5 cm
    assert not out.held and out.reason == "collided" and out.phase == "approach"


def test_a_trial_is_the_same_every_time():
    box = S.box(0.05, 0.08, 0.10)
    body = Body("object", "box", box.pose, box.parts)
    gripper, settings = Gripper(), Simulation()
    trials = Trials(
        model_xml([body], gripper, gripper.friction, settings), ["object"], settings, gripper
    )
    pose = top_grasp(0.10, (1, 0))
    first = trials.run(0, pose, 0.054, DEPTH)
    again = trials.run(0, pose, 0.054, DEPTH)
    assert first == again


def test_a_fixed_body_stays_where_it_is():
    box = S.box(0.05, 0.08, 0.10)
    arm = replace(S.robot_gripper(), x=0.3, base=0.2)
    bodies = [
        Body("object", "box", box.pose, box.parts),
        Body("arm", "robot_arm", arm.pose, arm.parts, fixed=True),
    ]
    gripper, settings = Gripper(), Simulation()
    trials = Trials(
        model_xml(bodies, gripper, gripper.friction, settings), ["object"], settings, gripper
    )
    import mujoco

    assert trials.run(0, top_grasp(0.10, (1, 0)), 0.054, DEPTH).held
    arm_id = mujoco.mj_name2id(trials.model, mujoco.mjtObj.mjOBJ_BODY, "arm")
    assert trials.model.body_jntnum[arm_id] == 0
    assert np.allclose(trials.data.xpos[arm_id], arm.pose[:3, 3], atol=1e-9)
