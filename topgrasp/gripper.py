"""The config's `gripper` section: the parallel-jaw gripper the grasp and quality stages share.

Its sizes are what algorithms/collision.py's three boxes are made of (its module docstring
draws them).
"""

from __future__ import annotations

from dataclasses import dataclass

from topgrasp.errors import ConfigError
from topgrasp.options import option


@dataclass(frozen=True)
class Gripper:
    """A parallel-jaw gripper (metres; the defaults are GPD's) and its friction, which the
    grasp and quality stages share.

    The config's `gripper` section.
    """

    max_opening: float = option(0.085, "widest the fingers open", low=0.0, low_open=True)
    min_opening: float = option(0.0, "narrowest they close", low=0.0)
    finger_width: float = option(
        0.01,
        "extent of a finger along the closing axis (GPD: finger_width)",
        low=0.0,
        low_open=True,
    )
    finger_thickness: float = option(
        0.02,
        "extent of a finger, and of the hand, along the third axis (GPD: hand_height)",
        low=0.0,
        low_open=True,
    )
    finger_length: float = option(
        0.05, "how far the fingers reach below the hand", low=0.0, low_open=True
    )
    hand_depth: float = option(
        0.06, "the hand's body above the fingers, along the approach", low=0.0, low_open=True
    )
    friction: float = option(
        0.5,
        "friction coefficient between fingers and objects (Dex-Net: 0.5)",
        low=0.0,
        low_open=True,
    )

    def __post_init__(self):
        sizes = (self.finger_width, self.finger_thickness, self.finger_length, self.hand_depth)
        if min(sizes) <= 0:
            raise ConfigError(f"gripper sizes must be positive: {self}")
        if not 0 <= self.min_opening <= self.max_opening:
            raise ConfigError(
                f"'min_opening' must not exceed 'max_opening'; got "
                f"{self.min_opening} > {self.max_opening}"
            )
