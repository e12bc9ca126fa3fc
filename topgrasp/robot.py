"""The config's `robot` section: where the robot stands, for grasps in its frame.

The write stage gives every grasp its pose in the robot frame (`pose_robot`) with it, and the
orientation stage places a model trained with each scene's robot base at its origin.
"""

from __future__ import annotations

from dataclasses import dataclass

from topgrasp.options import option


@dataclass(frozen=True)
class Robot:
    """Where the robot stands: grasp poses in its frame (write), and the base a model trained
    with it measures from (orientation)."""

    sensor_to_robot: list | None = option(
        None,
        "the sensor -> robot transform; when given, every grasp also gets its pose in "
        "the robot frame (pose_robot), and its origin is the robot's base",
    )
