"""Warnings for inputs topgrasp is not for: each rule on a synthetic case, both ways."""

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from topgrasp.algorithms import diagnostics

OBLIQUE = Path(__file__).resolve().parents[2] / "data" / "samples" / "seed_world_oblique.ply"
# A table seen obliquely: the plane y = 0 (up is -y, towards a sensor above it), stretching
# from z = 0.5 to 1.5 m away, so a crop at z <= 1 m cuts it.
UP, OFFSET = np.array([0.0, -1.0, 0.0]), 0.0
CLUSTER = dict(
    tolerance=0.015, min_height=0.01, max_height=0.5, min_points=100, where="0 <= z <= 1 m"
)


def _grid(x, y, z, step=0.005):
    axes = [np.arange(a, b + step / 2, step) if a != b else np.array([a]) for a, b in (x, y, z)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def _box(z0, lift=0.0, size=0.06):
    """A box's visible faces: its top and its front, lifted `lift` above the table."""
    top = _grid((0.0, size), (-(size + lift), -(size + lift)), (z0, z0 + size))
    front = _grid((0.0, size), (-(size + lift), -lift), (z0, z0))
    return np.concatenate([top, front])


TABLE_BEYOND = _grid((-0.3, 0.3), (0.0, 0.0), (1.0 + 0.005, 1.5), step=0.01)


def test_a_cluster_standing_on_the_table_beyond_the_crop_is_warned_about():
    beyond = np.concatenate([TABLE_BEYOND, _box(1.2)])
    warning = diagnostics.cropped_objects(beyond, UP, OFFSET, **CLUSTER)
    assert warning.startswith("the crop (0 <= z <= 1 m) dropped 1 cluster standing on")
    assert "0.06 m tall" in warning


@pytest.mark.parametrize(
    "beyond",
    [
        TABLE_BEYOND,  # only the table goes on: nothing lost
        np.concatenate([TABLE_BEYOND, _box(1.2, lift=0.2)]),  # floats above it (a robot's arm)
        np.concatenate([TABLE_BEYOND, _box(1.2, size=0.02)[:60]]),  # fewer than min_points
        np.zeros((0, 3)),
    ],
)
def test_nothing_standing_on_the_table_beyond_the_crop_is_no_warning(beyond):
    assert diagnostics.cropped_objects(beyond, UP, OFFSET, **CLUSTER) is None


def test_a_crop_keeping_less_than_half_is_warned_about():
    assert diagnostics.crop_share(100, 50, "r") is None
    warning = diagnostics.crop_share(100, 49, "0 <= z <= 1 m")
    assert warning.startswith("the crop (0 <= z <= 1 m) dropped 51 of the 100 finite points")
    assert diagnostics.crop_share(0, 0, "r") is None
    import topgrasp

    far = topgrasp.detect(np.array([[0.0, 0.0, 5.0], [0.1, 0.0, 5.0]]))
    assert far["status"].startswith("no_points") and far["warnings"] == []  # said already


def test_a_table_smaller_than_what_stands_on_it_is_warned_about():
    frame = np.eye(4)  # the table's plane is z = 0 here: footprints are (x, y)
    table = _grid((0.0, 0.1), (0.0, 0.1), (0.0, 0.0))
    big = _grid((0.0, 0.15), (0.0, 0.15), (0.05, 0.05))
    points = np.concatenate([table, big])
    rows_table, rows_big = np.arange(len(table)), len(table) + np.arange(len(big))
    warning = diagnostics.small_table(points, rows_table, [rows_big], frame)
    assert "smaller than the footprints of what stands on it" in warning
    assert diagnostics.small_table(points, rows_big, [rows_table], frame) is None
    assert diagnostics.small_table(points, rows_table, [], frame) is None


def test_the_warnings_reach_the_document_and_stderr(tmp_path):
    """seed_world_oblique.ply with the range cut at 0.9 m, through the cube and the bowl:
    both crop rules fire; at the default 1.5 m neither does. One line each on stderr,
    none with -q."""
    import topgrasp
    from cli.main import app

    assert topgrasp.detect(OBLIQUE)["warnings"] == []
    cut = topgrasp.detect(OBLIQUE, overrides={"crop.z_max": 0.9})["warnings"]
    assert len(cut) == 2 and "most of the scan lies outside" in cut[0]
    assert "standing on the table's plane beyond it" in cut[1]
    runner = CliRunner()
    args = ["detect", str(OBLIQUE), "-o", str(tmp_path / "g.json"), "--set", "crop.z_max=0.9"]
    loud = runner.invoke(app, args)
    assert loud.exit_code == 0
    lines = [line for line in loud.stderr.splitlines() if "warning" in line]
    assert len(lines) == 2 and all(
        line.startswith(f"topgrasp: warning: {OBLIQUE}: ") for line in lines
    )
    quiet = runner.invoke(app, args + ["-q"])
    assert quiet.exit_code == 0 and quiet.stderr == ""
