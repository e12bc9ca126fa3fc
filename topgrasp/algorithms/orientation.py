"""Directions up to sign, and where the robot's base is: what the learned orientation of a
grasp is computed from (stages/orientation.py, topgrasp/learn)."""

from __future__ import annotations

import numpy as np


def sign_free_mean(directions: np.ndarray) -> np.ndarray:
    """(G, K, 3) directions, each up to sign -> (G, 3) unit principal eigenvector of the sum
    of their outer products (v and -v count alike); NaN where any of a row's is NaN."""
    d = np.asarray(directions, dtype=float)
    out = np.full(d.shape[:1] + (3,), np.nan)
    ok = np.isfinite(d).all(axis=(1, 2))
    if ok.any():
        out[ok] = np.linalg.eigh(np.einsum("gki,gkj->gij", d[ok], d[ok]))[1][:, :, -1]
    return out


def robot_base(sensor_to_robot) -> np.ndarray:
    """(3,) the robot frame's origin in the sensor (input) frame."""
    T = np.array(sensor_to_robot)
    return -T[:3, :3].T @ T[:3, 3]
