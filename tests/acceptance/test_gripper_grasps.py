"""Grasps a real parallel-jaw gripper can execute, on generated scenes of known geometry.

Each scene is rendered by topgrasp's own depth camera (topgrasp.synth) with sensor noise,
written to a PLY and run through the default pipeline, so the whole chain is exercised.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from topgrasp.algorithms.collision import collisions
from topgrasp.config import resolve
from topgrasp.io.clouds import read_cloud, write_cloud
from topgrasp.pipeline import detect
from topgrasp.synth import shapes as S
from topgrasp.synth.render import Camera, render_scene

pytestmark = pytest.mark.slow  # the whole pipeline on whole scenes: `make test-fast` skips it

ROOT = Path(__file__).resolve().parents[2]
OBLIQUE = Camera.oblique(0.75, 35.0, 20.0)


def run_scene(tmp_path, objects, camera=OBLIQUE, overrides=()):
    cloud, gt = render_scene(objects, camera, seed=3)
    path = tmp_path / "scene.ply"
    write_cloud(path, cloud)
    return detect(path, resolve(None, list(overrides))), cloud, gt, camera


def the_object(scene, cloud, label):
    """The found object whose points mostly carry `label` in the rendered cloud."""
    found = [o for o in scene.objects if np.bincount(scene.cloud.labels[o.index]).argmax() == label]
    assert len(found) == 1, [(o.id, o.status) for o in scene.objects]
    return found[0]


def world_direction(camera, v):
    """A direction in the camera frame -> the world frame (z up)."""
    return camera.pose[:3, :3] @ v


@pytest.mark.parametrize(
    "sx, sy, yaw_deg", [(0.12, 0.05, 30.0), (0.08, 0.045, -60.0), (0.06, 0.04, 100.0)]
)
def test_box_is_grasped_across_its_narrow_side(tmp_path, sx, sy, yaw_deg):
    yaw = np.radians(yaw_deg)
    scene, cloud, gt, camera = run_scene(tmp_path, [S.box(sx, sy, 0.06).at(0.02, 0.01, yaw)])
    obj = the_object(scene, cloud, gt["objects"][0]["label"])
    best = obj.grasps[0]
    assert abs(best.width - sy) <= 0.003, best.width
    short_axis = np.array([-np.sin(yaw), np.cos(yaw), 0.0])  # the box's local y, in the world
    closing = world_direction(camera, best.closing)
    angle = np.degrees(np.arccos(min(1.0, abs(closing @ short_axis))))
    assert angle <= 3.0, angle
    assert best.metrics["force_closure"] == 1.0


def test_can_is_grasped_across_its_diameter(tmp_path):
    scene, cloud, gt, _ = run_scene(tmp_path, [S.cylinder(0.033, 0.12).at(0.0, 0.0)])
    obj = the_object(scene, cloud, gt["objects"][0]["label"])
    assert all(abs(g.width - 0.066) <= 0.003 for g in obj.grasps), [g.width for g in obj.grasps]


def test_bowl_wider_than_the_opening_is_pinched_at_its_rim(tmp_path):
    scene, cloud, gt, _ = run_scene(tmp_path, [S.bowl(0.098, 0.05, 0.006).at(0.0, 0.0)])
    obj = the_object(scene, cloud, gt["objects"][0]["label"])
    assert obj.grasps, obj.status
    assert all(g.method == "rim" and g.width < 0.03 for g in obj.grasps), [
        (g.method, g.width) for g in obj.grasps
    ]
    rim_points = scene.cloud.points[obj.top.plane.inliers]
    for g in obj.grasps:
        assert (
            np.linalg.norm(rim_points[:, None] - g.contacts[None], axis=2).min(axis=0).max() < 0.004
        )


def test_too_wide_object_says_why(tmp_path):
    scene, cloud, gt, _ = run_scene(tmp_path, [S.box(0.15, 0.12, 0.05).at(0.0, 0.0)])
    obj = the_object(scene, cloud, gt["objects"][0]["label"])
    assert not obj.grasps
    assert obj.status.startswith("no_grasp: ") and "wider than the gripper opens" in obj.status


@pytest.fixture(scope="module")
def clutter():
    path = ROOT / "data" / "samples" / "clutter.ply"
    return detect(path, resolve()), read_cloud(path).cloud


def test_clutter_grasps_touch_nothing_but_their_object(clutter):
    # Checked against the ground truth: every point of the ORIGINAL scan (not the
    # downsampled cloud the pipeline used) that belongs to the table or another object.
    scene, original = clutter
    cfg = resolve()
    finite = np.isfinite(original.points).all(axis=1)
    checked = 0
    for obj in scene.objects:
        label = np.bincount(scene.cloud.labels[obj.index]).argmax()
        others = original.points[finite & (original.labels != label) & (original.labels > 0)]
        for g in obj.grasps:
            hits = collisions(
                others,
                g.center[None],
                g.approach[None],
                g.closing[None],
                np.array([g.width]),
                np.array([g.depth]),
                cfg.gripper,
                clearance=0.0,
            )
            assert hits[0] == 0, (obj.id, g.method, g.width)
            checked += 1
    assert checked >= 20


def test_clutter_grasps_close_and_fit(clutter):
    scene, _ = clutter
    grasps = [g for o in scene.objects for g in o.grasps]
    assert sum(bool(o.grasps) for o in scene.objects) >= 10
    for g in grasps:
        assert g.metrics["force_closure"] == 1.0 and g.metrics["epsilon"] > 0
        assert 0 < g.width <= 0.085
        # in force closure at the gripper's 0.5, so at the next GraspNet level (0.6) too
        assert g.metrics["friction_score"] <= 0.6


def test_poses_are_right_handed_and_put_the_contacts_on_the_closing_axis(clutter):
    scene, _ = clutter
    for o in scene.objects:
        for g in o.grasps:
            R = g.pose[:3, :3]
            assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(R), 1)
            local = (g.contacts - g.pose[:3, 3]) @ R
            assert np.allclose(np.abs(local[:, 1]), g.width / 2, atol=0.002)
            assert np.allclose(R[:, 0], -scene.table.normal)


def test_scores_are_sorted_and_duplicates_suppressed(clutter):
    scene, _ = clutter
    for o in scene.objects:
        scores = [g.score for g in o.grasps]
        assert scores == sorted(scores, reverse=True)
        for i, a in enumerate(o.grasps):
            for b in o.grasps[i + 1 :]:
                near = np.linalg.norm(a.center - b.center) <= 0.01
                aligned = abs(a.closing @ b.closing) >= np.cos(np.radians(15))
                assert not (near and aligned)


def test_graspnet_export_and_robot_frame(tmp_path):
    from typer.testing import CliRunner

    from cli.main import app

    robot = [[0, -1, 0, 0.4], [1, 0, 0, 0.0], [0, 0, 1, 0.2], [0, 0, 0, 1]]
    out = tmp_path / "g.json"
    result = CliRunner().invoke(
        app,
        [
            "detect",
            str(ROOT / "data" / "samples" / "clutter.ply"),
            "-o",
            str(out),
            "-q",
            "--format",
            "graspnet",
            "--set",
            f"robot.sensor_to_robot={json.dumps(robot)}",
        ],
    )
    assert result.exit_code == 0, result.stderr
    doc = json.loads(out.read_text())
    array = np.load(out.with_suffix(".graspnet.npy"))
    grasps = [(o["id"], g) for o in doc["objects"] for g in o["grasps"]]
    assert array.shape == (len(grasps), 17)
    for row, (oid, g) in zip(array, grasps):
        pose = np.array(g["pose"])
        assert row[0] == g["score"] and row[1] == g["width"] and row[3] == g["depth"]
        assert row[2] == doc["config"]["gripper"]["finger_thickness"]
        assert np.array_equal(row[4:13].reshape(3, 3), pose[:3, :3])
        assert np.array_equal(row[13:16], pose[:3, 3]) and row[16] == oid
        assert np.allclose(np.array(g["pose_robot"]), np.array(robot) @ pose)


def test_bad_robot_transform_is_a_usage_error(tmp_path):
    from typer.testing import CliRunner

    from cli.main import app

    scaled = [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    result = CliRunner().invoke(
        app,
        [
            "detect",
            str(ROOT / "data" / "samples" / "clutter.ply"),
            "-o",
            str(tmp_path / "g.json"),
            "--set",
            f"robot.sensor_to_robot={json.dumps(scaled)}",
        ],
    )
    assert result.exit_code == 2
    assert "'sensor_to_robot' must be a 4x4 rigid transform" in result.stderr
    assert not (tmp_path / "g.json").exists()


def rotation_about(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@pytest.mark.parametrize("method", ["antipodal", "seed"])
def test_grasps_move_with_the_scene(tmp_path, method):
    # The same scan, rotated about the sensor's optical axis and shifted sideways (the
    # sensor stays at the origin, the table in range): every grasp must move with it and
    # keep its metrics. Downsampling is off: a voxel grid is tied to the axes.
    cloud, gt = render_scene(
        [S.box(0.08, 0.045, 0.06).at(0.0, 0.05, 0.3), S.cylinder(0.03, 0.1).at(-0.1, -0.05)],
        OBLIQUE,
        seed=5,
    )
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation_about([0.1, -0.2, 1.0], 0.7), [0.03, -0.02, 0.01]
    moved = cloud.take(np.arange(len(cloud)))
    moved = type(cloud)(
        points=cloud.points @ T[:3, :3].T + T[:3, 3],
        index=cloud.index,
        colors=cloud.colors,
        labels=cloud.labels,
        width=cloud.width,
        height=cloud.height,
    )
    overrides = ["downsample.enabled=false", f"grasp.method={method}"]
    results = []
    for name, c in (("a.ply", cloud), ("b.ply", moved)):
        write_cloud(tmp_path / name, c)
        results.append(detect(tmp_path / name, resolve(None, overrides)))
    a, b = results
    assert len(a.objects) == len(b.objects) == 2
    for oa, ob in zip(a.objects, b.objects):
        assert len(oa.grasps) == len(ob.grasps) >= 1
        for ga, gb in zip(oa.grasps, ob.grasps):
            assert np.allclose(T[:3, :3] @ ga.center + T[:3, 3], gb.center, atol=1e-6)
            assert np.allclose(T[:3, :3] @ ga.approach, gb.approach, atol=1e-6)
            assert abs(abs((T[:3, :3] @ ga.closing) @ gb.closing) - 1) < 1e-6
            assert ga.width == pytest.approx(gb.width, abs=1e-6)
            for key, value in ga.metrics.items():
                assert value == pytest.approx(gb.metrics[key], rel=1e-5, abs=1e-9), key


# --- low, flat objects --------------------------------------------------------------------
# A robot picks a clamp, scissors or a marker 1 to 3 cm tall every day: the fingertips go
# down to a few millimetres above the table, and the table must still be checked truthfully.

LOW_CAMERAS = {
    "oblique": Camera.oblique(0.7, 40.0, 20.0),
    "steep": Camera.oblique(0.6, 55.0, -60.0),
}
# each with the width across it: the marker's diameter, the clamp's arm, a blade
LOW_OBJECTS = {
    "marker 1.5 cm": (lambda: S.marker(0.0075).at(0.0, 0.0, 0.4), 0.015),
    "clamp 2 cm": (lambda: S.clamp(height=0.02).at(0.0, 0.0, 0.7), 0.022),
    "scissors": (lambda: S.scissors().at(0.0, 0.0, -0.3), 0.016),
}


@pytest.mark.parametrize("camera", LOW_CAMERAS, ids=str)
@pytest.mark.parametrize("name", LOW_OBJECTS, ids=str)
def test_low_flat_object_gets_a_grasp_that_holds_no_table_point(tmp_path, name, camera):
    from topgrasp.algorithms.grasps import MIN_DEPTH, TABLE_CLEARANCE

    shape, across = LOW_OBJECTS[name]
    scene, cloud, gt, _ = run_scene(tmp_path, [shape()], LOW_CAMERAS[camera])
    label = gt["objects"][0]["label"]
    obj = the_object(scene, cloud, label)
    assert obj.grasps, obj.status
    # across it (the marker's contacts lie where its top band ends, below the top and above
    # its widest line, so its grasp is up to a few millimetres narrower than the marker)
    assert abs(obj.grasps[0].width - across) <= 0.005, obj.grasps[0].width
    # Every rendered point of the table (the whole scan, not the downsampled cloud), with no
    # clearance: the fingers and the hand must hold none of them.
    table = cloud.points[
        np.isfinite(cloud.points).all(axis=1) & (cloud.labels > 0) & (cloud.labels != label)
    ]
    gripper = resolve().gripper
    for g in obj.grasps:
        assert g.metrics["force_closure"] == 1.0
        assert 0 < g.width <= gripper.max_opening
        hits = collisions(
            table,
            g.center[None],
            g.approach[None],
            g.closing[None],
            [g.width],
            [g.depth],
            gripper,
            clearance=0.0,
        )
        assert hits[0] == 0, (g.width, g.depth)
        # the fingertips stop above the table, and reach below the contacts
        tips = scene.table.height(g.center[None])[0] - g.depth
        assert tips >= TABLE_CLEARANCE - 1e-9 and g.depth >= MIN_DEPTH - 1e-12, (tips, g.depth)
        # both contacts on the object (within 5 mm of its rendered points)
        own = cloud.points[cloud.labels == label]
        assert np.linalg.norm(own[:, None] - g.contacts[None], axis=2).min(axis=0).max() <= 0.005


def test_sheet_too_thin_for_the_fingers_says_why(tmp_path):
    # A 5 mm sheet (kept as an object: clusters start 3 mm above the table here): its contacts
    # are 5 mm up, where the fingertips stop, so no finger can get around it.
    scene, cloud, gt, _ = run_scene(
        tmp_path,
        [S.box(0.08, 0.05, 0.005).at(0.0, 0.0, 0.2)],
        overrides=["cluster.min_height=0.003"],
    )
    obj = the_object(scene, cloud, gt["objects"][0]["label"])
    assert not obj.grasps
    assert obj.status.startswith("no_grasp: too low: the contacts are at most 0.00"), obj.status
    assert "fingertips kept 0.005 m above it cannot reach 0.003 m below them" in obj.status
