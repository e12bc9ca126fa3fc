"""The config's `sim` section: how `topgrasp sim` and `eval --simulate` test each grasp.

The trial is ACRONYM's (Eppner et al. 2021): close with a stated force, lift, shake along
and about each axis, and see whether the object is still in the hand.
"""

from __future__ import annotations

from dataclasses import dataclass

from topgrasp.options import option


@dataclass(frozen=True)
class Simulation:
    """How each grasp is tried in the physics simulator (topgrasp sim, eval --simulate)."""

    grip_force: float = option(
        20.0,
        "force (N) each finger closes with (a Robotiq 2F-85 grips with 20-235 N)",
        low=0.0,
        low_open=True,
    )
    approach: float = option(
        0.05, "how far (m) above the grasp, along its approach, the hand starts", low=0.0
    )
    lift: float = option(0.10, "how far (m) the hand lifts the object", low=0.0, low_open=True)
    shake_acceleration: float = option(
        10.0, "peak acceleration (m/s^2) of the shake along each axis", low=0.0
    )
    shake_angular_acceleration: float = option(
        40.0, "peak angular acceleration (rad/s^2) of the shake about each axis", low=0.0
    )
    shake_frequency: float = option(
        3.0, "frequency (Hz) of the shake: one period per axis", low=0.0, low_open=True
    )
    held_motion: float = option(
        0.02,
        "how far (m) the object may move in the hand, from closed to shaken, and still count "
        "as held",
        low=0.0,
        low_open=True,
    )
    held_rotation_deg: float = option(
        20.0,
        "how far (degrees) the object may turn in the hand and still count as held",
        low=0.0,
        low_open=True,
    )
    pushed: float = option(
        0.01,
        "an object moved further than this (m) by the approach or the closing was pushed",
        low=0.0,
        low_open=True,
    )
    pushed_deg: float = option(
        10.0,
        "an object turned further than this (degrees) by the approach or the closing was pushed",
        low=0.0,
        low_open=True,
    )
    density: float = option(
        400.0,
        "kg/m^3 of objects whose kind has none of its own (boxes, blocks)",
        low=0.0,
        low_open=True,
    )
    object_friction: float = option(
        0.5, "friction coefficient between objects and with the table", low=0.0
    )
    timestep: float = option(0.001, "simulation step (s)", low=0.0, low_open=True, high=0.01)
    finger_damping: float = option(
        100.0,
        "damping (N s/m) of each finger's slide: the closing speed is force/damping",
        low=0.0,
        low_open=True,
    )
    noslip_iterations: int = option(
        5, "MuJoCo's no-slip solver iterations: friction without creep", low=0
    )
