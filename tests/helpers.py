"""Shared helpers of the acceptance tests: where the data lives, cached runs, geometry checks.

The real scans are never part of the repository: they are read from ../shared/data/real
(relative to the repository root) and every test that needs them skips cleanly when that
folder is absent (a user's fresh checkout has no ../shared).
"""

from __future__ import annotations

from collections import Counter
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from topgrasp.config import resolve
from topgrasp.io.clouds import read_cloud
from topgrasp.pipeline import detect

REPO = Path(__file__).resolve().parents[1]
SAMPLES = REPO / "data" / "samples"
CONFIGS = REPO / "configs"
REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real"


def real_path(*parts: str) -> Path:
    """A file of the real-scan folder; skips the test when the folder (or file) is absent."""
    if not REAL.is_dir():
        pytest.skip(f"real scans not available ({REAL} is absent)")
    path = REAL.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} is absent")
    return path


def real_glob(folder: str, pattern: str) -> list[str]:
    """File names matching `pattern` in a real-scan folder, for parametrizing at collection
    time; one placeholder name when the folder is absent, so the test collects and skips."""
    where = REAL / folder
    names = sorted(p.name for p in where.glob(pattern)) if where.is_dir() else []
    return names or [f"<no {folder}/{pattern}>"]


@cache
def run(path: str, config: str | None = None, overrides: tuple[str, ...] = ()):
    """detect() on `path` with a config file and `--set` overrides; cached (scenes are frozen)."""
    return detect(path, resolve(config, list(overrides)))


@cache
def finite_points(path: str) -> np.ndarray:
    """The finite points of a file, (N, 3)."""
    p = read_cloud(path).cloud.points
    return p[np.isfinite(p).all(axis=1)]


def nn_distance(query: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """For each query point, the distance to its nearest reference point."""
    return cKDTree(reference).query(np.atleast_2d(query))[0]


def share_within(query: np.ndarray, reference: np.ndarray, radius: float) -> float:
    """The share of `query` points with a `reference` point within `radius`."""
    if len(query) == 0:
        return 0.0
    return float(np.mean(nn_distance(query, reference) <= radius))


def majority_label(scene, obj) -> tuple[int, float]:
    """The ground-truth label most of an object's points carry, and the share carrying it."""
    labels = scene.cloud.labels[obj.index]
    label, count = Counter(labels.tolist()).most_common(1)[0]
    return int(label), count / len(labels)


def object_points(scene, obj) -> np.ndarray:
    return scene.cloud.points[obj.index]


def band_points(scene, obj) -> np.ndarray:
    """The object's top band (the points its top surface and outline were made from)."""
    return scene.cloud.points[obj.top.plane.inliers]


def describe_objects(scene) -> str:
    """One line per found object, for assertion messages."""
    lines = [f"status {scene.status!r}"]
    for obj in scene.objects or ():
        pts = object_points(scene, obj)
        top = f"top {obj.top.height:.4f} m" if obj.top is not None else "no top"
        lines.append(
            f"  object {obj.id}: {len(pts)} points, centroid "
            f"{np.round(pts.mean(axis=0), 3).tolist()}, {top}, "
            f"{len(obj.grasps)} grasp(s), status {obj.status!r}"
        )
    return "\n".join(lines)
