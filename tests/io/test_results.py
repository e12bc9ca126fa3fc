"""The grasps document (io/results.py): what it holds of a scene, the rows encoding, the
readers back from it, and the errors that name the file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from topgrasp import __version__
from topgrasp.errors import InputError
from topgrasp.io.limits import MAX_COORDINATE
from topgrasp.io.results import (
    check_document,
    decode_rows,
    encode_rows,
    grasp_from,
    plane_from,
    read_document,
    rows_count,
    scene_document,
)


@pytest.mark.parametrize("seed", range(5))
def test_rows_decode_to_the_sorted_rows_encoded(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 2000))
    rows = rng.choice(n, size=int(rng.integers(0, n + 1)), replace=False)
    counts = encode_rows(rows)
    assert rows_count(counts, n) == len(rows)
    assert decode_rows(counts, n).tolist() == sorted(rows.tolist())


@pytest.mark.parametrize(
    "counts, words",
    [
        ([1, 2, 3], "an even number of counts"),
        ("12", "an even number of counts"),
        ([1, -2], "counts >= 0"),
        ([1, True], "counts >= 0"),
        ([1, 2.0], "counts >= 0"),
        ([5, 6], "past the 10 rows of the file"),
    ],
)
def test_rows_that_are_no_rows_of_the_file_are_refused(counts, words):
    with pytest.raises(ValueError, match=words):
        rows_count(counts, 10)
    with pytest.raises(ValueError, match=words):
        decode_rows(counts, 10)


def test_the_document_describes_the_scene(antipodal):
    scene, config, doc = antipodal
    assert (doc["schema"], doc["version"], doc["frame"], doc["units"]) == (
        "topgrasp.grasps",
        1,
        "input",
        "metres",
    )
    assert doc["generator"] == f"topgrasp {__version__}"
    assert doc["input"]["path"] == scene.source.path
    assert doc["input"]["sha256"] == scene.source.sha256
    assert (doc["input"]["width"], doc["input"]["height"]) == (640, 480)
    assert doc["n_points"] == len(scene.cloud) < doc["input"]["n_points"]
    assert doc["config"] == config
    assert [t["stage"] for t in doc["timings"]] == [run.name for run in scene.history]
    assert doc["total_seconds"] == pytest.approx(sum(t["seconds"] for t in doc["timings"]))
    assert doc["table"]["n_inliers"] == len(scene.table.inliers)
    np.testing.assert_allclose(doc["table"]["normal"], scene.table.normal)
    json.dumps(doc, allow_nan=False)  # a JSON file, no NaN
    check_document(doc, "here")


def test_each_object_names_the_file_rows_of_its_points(antipodal):
    scene, _, doc = antipodal
    assert [o["id"] for o in doc["objects"]] == [obj.id for obj in scene.objects]
    for entry, obj in zip(doc["objects"], scene.objects):
        n_rows = doc["input"]["n_points"]
        assert entry["n_points"] == len(obj.index)
        assert decode_rows(entry["rows"], n_rows).tolist() == sorted(
            scene.cloud.index[obj.index].tolist()
        )
        assert len(entry["grasps"]) == len(obj.grasps)
        assert entry["status"] == obj.status


def test_grasps_come_back_from_the_document(antipodal):
    scene, _, doc = antipodal
    for entry, obj in zip(doc["objects"], scene.objects):
        for d, g in zip(entry["grasps"], obj.grasps):
            back = grasp_from(d)
            assert back.method == g.method == d["method"]
            for name in (
                "contacts",
                "normals",
                "center",
                "approach",
                "closing",
                "pose",
                "contacts2d",
                "normals2d",
            ):
                np.testing.assert_allclose(getattr(back, name), getattr(g, name), atol=1e-12)
            assert back.width == pytest.approx(g.width)
            assert back.metrics == pytest.approx(g.metrics)


def test_a_sensor_to_robot_transform_adds_each_grasps_robot_pose(antipodal):
    scene, config, _ = antipodal
    robot = np.eye(4)
    robot[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    robot[:3, 3] = [0.4, -0.1, 0.2]
    doc = scene_document(scene, {**config, "robot": {"sensor_to_robot": robot.tolist()}})
    grasps = [g for o in doc["objects"] for g in o["grasps"]]
    assert grasps
    for g in grasps:
        np.testing.assert_allclose(g["pose_robot"], robot @ np.array(g["pose"]), atol=1e-12)


def test_planes_topgrasp_could_not_have_written_are_refused():
    good = {"normal": [0.0, 0.0, 1.0], "offset": -0.8, "frame": np.eye(4).tolist()}
    plane = plane_from(good, np.arange(3))
    assert plane.offset == pytest.approx(-0.8) and plane.inliers.tolist() == [0, 1, 2]
    with pytest.raises(ValueError, match="the table's normal .* is not a unit vector"):
        plane_from({**good, "normal": [0.0, 0.0, 2.0]}, np.arange(3))
    with pytest.raises(ValueError, match="object 3's top surface's offset or frame is beyond"):
        plane_from({**good, "offset": 10 * MAX_COORDINATE}, np.arange(3), "object 3's top surface")


def _written(tmp_path, doc, name="g.json"):
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


def test_read_document_gives_back_what_was_written(tmp_path, antipodal):
    _, _, doc = antipodal
    assert read_document(_written(tmp_path, doc)) == json.loads(json.dumps(doc))


@pytest.mark.parametrize(
    "edit, words",
    [
        (
            lambda d: {**d, "schema": "topgrasp.ground_truth"},
            "not a topgrasp.grasps document (schema: 'topgrasp.ground_truth')",
        ),
        (lambda d: [d], "not a topgrasp.grasps document (schema: 'list')"),
        (lambda d: {**d, "version": 2}, "topgrasp.grasps version 2; this topgrasp reads version 1"),
        (
            lambda d: {**d, "objects": "none"},
            "not a valid topgrasp.grasps document: objects: 'none' is not of type 'array'",
        ),
    ],
)
def test_documents_of_another_kind_are_refused_naming_the_file(tmp_path, antipodal, edit, words):
    _, _, doc = antipodal
    path = _written(tmp_path, edit(doc))
    with pytest.raises(InputError) as e:
        read_document(path)
    assert str(e.value).startswith(f"{path}: ")
    assert words in str(e.value)


def test_files_that_are_no_json_are_refused_naming_the_file(tmp_path):
    missing = tmp_path / "missing.json"
    with pytest.raises(InputError, match=f"^{missing}: "):
        read_document(missing)
    broken = tmp_path / "broken.json"
    broken.write_text('{"schema": ')
    with pytest.raises(InputError, match=f"^{broken}: not valid JSON"):
        read_document(broken)
