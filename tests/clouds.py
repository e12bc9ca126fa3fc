"""Small clouds and broken files the tests make (light to import: the corpus cases' make.py
files use them too, each in a process of its own)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from topgrasp.model import Cloud


def plane_cloud(n: int = 20000, z: float = 0.8, seed: int = 0) -> Cloud:
    """A bare table seen from above: a noisy horizontal plane, nothing on it."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.3, 0.3, (n, 2))
    points = np.c_[xy, z + 0.001 * rng.standard_normal(n)]
    return Cloud(points=points, index=np.arange(n))


def small_cloud(n: int = 1000, seed: int = 0) -> Cloud:
    return Cloud(points=np.random.default_rng(seed).random((n, 3)), index=np.arange(n))


def cut(path: Path, nbytes: int) -> Path:
    """The file without its last `nbytes` (a download cut short)."""
    data = path.read_bytes()
    path.write_bytes(data[:-nbytes])
    return path
