"""Grasps as graspnetAPI's array, so users can feed graspnetAPI's tools (GraspGroup).

One row of 17 floats per grasp: score, width, height, depth, rotation (3x3, row-major),
translation (3), object id. graspnetAPI's gripper frame is ours: x the approach, y the
closing axis; translation is the grasp centre between the fingers; height is the finger's
extent along the third axis; depth how far the fingers reach past the centre.
"""

from __future__ import annotations

from typing import Any

import numpy as np

COLUMNS = 17


def graspnet_array(doc: dict[str, Any]) -> np.ndarray:
    """(G, 17) float64 from a grasps document (topgrasp.grasps), in the input frame."""
    height = doc["config"]["gripper"]["finger_thickness"]
    rows = []
    for obj in doc["objects"]:
        for g in obj["grasps"]:
            pose = np.array(g["pose"])
            rows.append(
                [
                    g["score"],
                    g["width"],
                    height,
                    g["depth"],
                    *pose[:3, :3].reshape(9),
                    *pose[:3, 3],
                    obj["id"],
                ]
            )
    return np.array(rows, dtype=np.float64).reshape(-1, COLUMNS)
