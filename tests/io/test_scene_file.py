"""Stage files (io/scene_file.py): a scene saved comes back as the same scene, and a file that
is no stage file says so, naming itself."""

from __future__ import annotations

import json

import numpy as np
import pytest

from topgrasp.errors import InputError
from topgrasp.io.clouds import read_cloud, write_cloud, write_pcd
from topgrasp.io.results import scene_document
from topgrasp.io.scene_file import MARKER, is_scene_file, load_scene, raw_scene, save_scene


@pytest.fixture(scope="module")
def saved(antipodal, tmp_path_factory):
    scene, config, _ = antipodal
    path = tmp_path_factory.mktemp("stage") / "grasp.ply"
    save_scene(path, scene, config)
    return path


def test_a_saved_scene_comes_back(antipodal, saved):
    scene, config, doc = antipodal
    back = load_scene(saved)
    np.testing.assert_allclose(back.cloud.points, scene.cloud.points)
    assert back.cloud.index.tolist() == scene.cloud.index.tolist()
    assert back.source == scene.source
    assert back.table.inliers.tolist() == scene.table.inliers.tolist()
    np.testing.assert_allclose(back.table.normal, scene.table.normal)
    assert [o.id for o in back.objects] == [o.id for o in scene.objects]
    for b, o in zip(back.objects, scene.objects):
        assert b.index.tolist() == o.index.tolist() and b.status == o.status
        assert b.top.plane.inliers.tolist() == o.top.plane.inliers.tolist()
        assert b.top.outline.area == pytest.approx(o.top.outline.area)
        assert len(b.grasps) == len(o.grasps)
        for bg, og in zip(b.grasps, o.grasps):
            np.testing.assert_allclose(bg.pose, og.pose, atol=1e-12)
    again = scene_document(back, config)
    assert [o["rows"] for o in again["objects"]] == [o["rows"] for o in doc["objects"]]
    assert again["status"] == doc["status"]


def test_the_stage_file_is_a_ply_with_its_columns_and_the_document(antipodal, saved):
    scene, _, doc = antipodal
    loaded = read_cloud(saved)
    assert set(loaded.columns) == {"table", "object", "top"}
    assert int(loaded.columns["table"].sum()) == len(scene.table.inliers)
    ids = loaded.columns["object"]
    assert sorted(set(ids.tolist()) - {-1}) == [o.id for o in scene.objects]
    assert [c for c in loaded.comments if c.startswith(MARKER)] == list(loaded.comments[:1])
    assert (
        json.loads(loaded.comments[0][len(MARKER) :])["objects"][0]["id"] == doc["objects"][0]["id"]
    )


def test_only_a_ply_with_the_scene_comment_is_a_stage_file(tmp_path, antipodal, saved):
    scene, _, _ = antipodal
    plain = tmp_path / "plain.ply"
    write_cloud(plain, scene.cloud)
    pcd = tmp_path / "plain.pcd"
    write_pcd(pcd, scene.cloud)
    text = tmp_path / "notes.ply"
    text.write_text("not a point cloud\n")
    assert is_scene_file(saved)
    for path in (plain, pcd, text, tmp_path / "missing.ply", tmp_path):
        assert not is_scene_file(path)


def test_a_file_that_is_no_stage_file_is_refused_naming_it(tmp_path, antipodal):
    scene, _, _ = antipodal
    plain = tmp_path / "plain.ply"
    write_cloud(plain, scene.cloud)
    with pytest.raises(
        InputError,
        match=f"^{plain}: not a readable topgrasp stage file "
        f"\\(no 'topgrasp-scene' header comment\\)",
    ):
        load_scene(plain)
    broken = tmp_path / "broken.ply"
    write_cloud(broken, scene.cloud, comments=[MARKER + '{"schema":'])
    with pytest.raises(InputError, match=f"^{broken}: its header's document: not valid JSON"):
        load_scene(broken)


def test_a_raw_scene_knows_only_its_file(tmp_path):
    scene = raw_scene(tmp_path / "scan.pcd")
    assert scene.source.path == str(tmp_path / "scan.pcd")
    assert scene.cloud is None and scene.objects is None and scene.history == ()
