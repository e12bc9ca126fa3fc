"""What the README says about frames, checked: the table frame's axes, the approach's sign,
and what the GraspNet export's object id is."""

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cli.main import app

SAMPLES = Path(__file__).resolve().parents[1] / "data" / "samples"
OBLIQUE = SAMPLES / "seed_world_oblique.ply"  # an oblique view: no axis is trivially aligned


@pytest.fixture(scope="module")
def doc(tmp_path_factory):
    out = tmp_path_factory.mktemp("frames") / "g.json"
    done = CliRunner().invoke(
        app, ["detect", str(OBLIQUE), "-o", str(out), "-q", "--format", "graspnet"]
    )
    assert done.exit_code == 0, done.stderr
    return json.loads(out.read_text()), np.load(out.with_suffix(".graspnet.npy"))


def test_the_table_frame(doc):
    """Columns x, y, z, origin (local -> input): z the table's normal, towards the sensor
    (the input frame's origin); x the sensor's x axis laid into the table; y = z x x;
    origin on the plane, at the table points' centre."""
    d, _ = doc
    T = np.array(d["table"]["frame"])
    x, y, z, origin = T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3]
    n, offset = np.array(d["table"]["normal"]), d["table"]["offset"]
    assert np.allclose(z, n) and np.allclose(T[3], [0, 0, 0, 1])
    assert n @ np.zeros(3) + offset > 0  # the sensor is above the table: on the normal's side
    assert abs(n @ origin + offset) < 1e-9  # origin on the plane
    sensor_x = np.array([1.0, 0, 0]) - n[0] * n
    assert np.allclose(x, sensor_x / np.linalg.norm(sensor_x))
    assert np.allclose(np.cross(z, x), y) and np.isclose(np.linalg.det(T[:3, :3]), 1)
    from topgrasp.config import resolve
    from topgrasp.io.scene_file import raw_scene
    from topgrasp.pipeline import Context, run_stages

    scene = run_stages(
        raw_scene(OBLIQUE), ["load", "crop", "downsample", "table"], Context(resolve())
    )
    centre = scene.cloud.points[scene.table.inliers].mean(axis=0)  # the kept points' centre
    assert np.allclose(centre - (n @ centre + offset) * n, origin, atol=1e-9)


def test_the_approach_points_into_the_object(doc):
    """approach = -normal: from the hand down through the top into the object; pose columns
    approach, closing, approach x closing, centre (gripper -> input)."""
    d, _ = doc
    n = np.array(d["table"]["normal"])
    for obj in d["objects"]:
        for g in obj["grasps"]:
            pose, approach = np.array(g["pose"]), np.array(g["approach"])
            assert np.allclose(approach, -n)
            assert np.allclose(pose[:3, 0], approach) and np.allclose(pose[:3, 1], g["closing"])
            assert np.allclose(pose[:3, 2], np.cross(approach, g["closing"]))
            assert np.allclose(pose[:3, 3], g["center"])
            # the top's centroid lies ahead of the hand, along the approach, at most at the
            # contacts' height: the object is where the approach points
            below = np.array(obj["top_surface"]["centroid"]) - np.array(g["center"])
            assert below @ approach > -0.003


def test_the_graspnet_object_id_is_the_cluster_id(doc):
    """The 17th column is the JSON object's `id`, the cluster stage's numbering 0, 1, ...
    of this scene (in the order the cluster stage found them, not by size: its feet and
    floors join later), not an index into GraspNet's 88 objects."""
    d, array = doc
    ids = [obj["id"] for obj in d["objects"] for _ in obj["grasps"]]
    assert array[:, 16].tolist() == ids
    assert [obj["id"] for obj in d["objects"]] == list(range(len(d["objects"])))
    assert array[:, 0].tolist() == [g["score"] for o in d["objects"] for g in o["grasps"]]
