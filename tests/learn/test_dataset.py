"""The labelled-grasp format: generation in the paper's setting, loading, validation."""

from __future__ import annotations

import json
import shutil
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from topgrasp.errors import InputError
from topgrasp.io.clouds import read_cloud, write_pcd
from topgrasp.learn import generate as G
from topgrasp.learn.generate import generate
from topgrasp.learn.labels import LABELS_FILE, Dataset, load_dataset
from topgrasp.model import Cloud
from topgrasp.synth.render import object_label

REPO = Path(__file__).resolve().parents[2]
SHIPPED = REPO / "data" / "samples" / "grasp_labels"
N = 24  # 3 scenes of 8 objects


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sign-free angles between the rows of a and b (unit), degrees."""
    return np.degrees(np.arccos(np.clip(np.abs(np.sum(a * b, axis=1)), 0.0, 1.0)))


def _schema() -> dict:
    from topgrasp.io.results import schema

    return schema("grasp_labels")


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    folder = tmp_path_factory.mktemp("grasp_labels")
    return folder, generate(folder, n_grasps=N, seed=0)


@pytest.fixture(scope="module")
def loaded(made):
    return load_dataset(made[0])


def _world(ds: Dataset) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grasp points, exact labels and labels in the generator's world frame (z up)."""
    cam = G.camera()
    rot = cam.rotation
    return cam.to_world(ds.points), ds.exact_labels @ rot.T, ds.labels @ rot.T


# ---------------------------------------------------------------- round trip


def test_round_trip_counts_and_unit_labels(made, loaded):
    g = made[1]
    assert len(loaded) == N == len(g.labels)
    assert loaded.scene_names == ("scene_00", "scene_01", "scene_02")
    assert [p.name for p in loaded.cloud_files] == [p.name for p in g.clouds]
    assert Counter(loaded.scene.tolist()) == {0: 8, 1: 8, 2: 8}
    np.testing.assert_allclose(np.linalg.norm(loaded.labels, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(loaded.labels, g.labels, atol=1e-8)
    np.testing.assert_allclose(loaded.exact_labels, g.exact_labels, atol=1e-8)
    assert set(loaded.kinds) == {"cup", "plate", "block"}
    assert all(o for o in loaded.objects)
    for c in loaded.clouds:
        assert c.dtype == np.float64 and c.shape[1] == 3 and np.isfinite(c).all()


def test_grasp_points_lie_on_their_objects_in_the_clouds(loaded):
    for s, path in enumerate(loaded.cloud_files):
        cf = read_cloud(path).cloud
        rows = np.flatnonzero(loaded.scene == s)
        gap, j = cKDTree(cf.points).query(loaded.points[rows])
        assert gap.max() <= 0.005  # in fact each is a rendered point: gap 0
        assert gap.max() < 1e-9
        for i, row in zip(rows, j):  # the point belongs to its object (object k: label 20+10k)
            k = int(loaded.objects[i].rsplit("_", 1)[1])
            assert cf.labels[row] == object_label(k)


def test_robot_base_and_up_are_recorded(loaded):
    cam = G.camera()
    expected = cam.to_camera(np.array([G.ROBOT_BASE]))[0]
    np.testing.assert_allclose(loaded.robot_base, np.tile(expected, (3, 1)), atol=1e-8)
    np.testing.assert_allclose(loaded.up, np.tile(cam.rotation.T @ [0, 0, 1], (3, 1)), atol=1e-8)


def test_distances_span_both_sides_of_the_reach_boundary(made, loaded):
    d = loaded.distances()
    assert np.isfinite(d).all() and d.min() >= 0.2 and d.max() <= 0.6
    np.testing.assert_allclose(d, made[1].distances, atol=1e-6)
    near = d < G.REACH_BOUNDARY
    assert np.array_equal(near, made[1].vertical)
    assert np.abs(d - G.REACH_BOUNDARY).min() >= 0.015  # each side unambiguous
    kinds = np.array(loaded.kinds)
    for kind in ("cup", "plate", "block"):
        assert near[kinds == kind].any() and (~near[kinds == kind]).any(), kind


def test_labels_follow_the_arm_constraint_and_the_geometry(made, loaded):
    p, exact, _ = _world(loaded)
    u = p * [1, 1, 0]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    vertical = made[1].vertical
    kinds = np.array(loaded.kinds)
    # Within 0.35 m: a top-down grasp, so the fingers close horizontally ...
    assert np.abs(exact[vertical, 2]).max() < 1e-6
    # ... beyond it: the approach runs along the reach, so they close across it.
    assert np.abs(np.sum(exact * u, axis=1)[~vertical]).max() < 1e-6
    # A plate beyond the boundary is pinched across its thickness (vertical), cups and
    # blocks across the reach (horizontal).
    far_plate = ~vertical & (kinds == "plate")
    np.testing.assert_allclose(np.abs(exact[far_plate, 2]), 1.0, atol=1e-6)
    far_other = ~vertical & (kinds != "plate")
    assert np.abs(exact[far_other, 2]).max() < 1e-6
    # The rule on its own: a cup rim point 0.3 m out (vertical) and 0.45 m out (horizontal).
    r = np.array([np.cos(0.3), np.sin(0.3), 0.0])
    label, approach, is_vertical = G.exact_label([0.0, 0.3, 0.08], r, r)
    assert is_vertical and np.allclose(label, r) and np.allclose(approach, [0, 0, -1])
    label, approach, is_vertical = G.exact_label([0.0, 0.45, 0.08], r, r)
    assert not is_vertical and np.allclose(approach, [0, 1, 0])
    assert np.allclose(np.abs(label), [1, 0, 0])
    # A plate's edge: horizontal pinch within reach, vertical beyond.
    label, _, _ = G.exact_label([0.0, 0.3, 0.015], [0, 0, 1], [0, -1, 0])
    assert np.allclose(np.abs(label), [0, 1, 0])
    label, _, _ = G.exact_label([0.0, 0.45, 0.015], [0, 0, 1], [0, -1, 0])
    assert np.allclose(np.abs(label), [0, 0, 1])


def test_label_noise_is_present_and_bounded(made, loaded):
    g = made[1]
    angles = _angles_deg(loaded.labels, loaded.exact_labels)
    np.testing.assert_allclose(angles, g.noise_deg, atol=1e-4)
    assert angles.min() >= 0.9 and angles.max() < 20.0
    assert angles.max() <= G.NOISE_MAX_DEG + 1e-6
    assert 2.0 < angles.mean() < 10.0  # human-like: a few degrees, sometimes more
    signs = np.sign(np.sum(loaded.labels * loaded.exact_labels, axis=1))
    assert (signs > 0).any() and (signs < 0).any()  # sign-free: both signs occur


def test_generation_is_deterministic(made, tmp_path):
    folder, _ = made
    generate(tmp_path / "again", n_grasps=N, seed=0)
    names = sorted(p.name for p in folder.iterdir())
    assert names == sorted(p.name for p in (tmp_path / "again").iterdir())
    assert names == [LABELS_FILE, "scene_00.ply", "scene_01.ply", "scene_02.ply"]
    for name in names:
        assert (folder / name).read_bytes() == (tmp_path / "again" / name).read_bytes(), name
    generate(tmp_path / "other", n_grasps=N, seed=1)
    assert (tmp_path / "other" / LABELS_FILE).read_bytes() != (folder / LABELS_FILE).read_bytes()


def test_generated_labels_follow_the_schema(made):
    import jsonschema

    doc = json.loads((made[0] / LABELS_FILE).read_text())
    jsonschema.Draft202012Validator(_schema()).validate(doc)


# ---------------------------------------------------------------- the shipped set


def test_shipped_set_loads_and_follows_the_schema():
    import jsonschema

    validator = jsonschema.Draft202012Validator(_schema())
    validator.check_schema(_schema())
    validator.validate(json.loads((SHIPPED / LABELS_FILE).read_text()))
    ds = load_dataset(SHIPPED)
    assert len(ds) == 80 and len(ds.scene_names) == 10
    assert ds.exact_labels is not None
    d = ds.distances()
    assert d.min() >= 0.2 and d.max() <= 0.6
    assert 30 <= np.count_nonzero(d < G.REACH_BOUNDARY) <= 50
    assert Counter(ds.kinds).keys() == {"cup", "plate", "block"}
    assert min(Counter(ds.kinds).values()) >= 25
    assert _angles_deg(ds.labels, ds.exact_labels).max() < 20.0
    files = [p for p in SHIPPED.iterdir() if p.is_file()]
    assert sorted(p.name for p in files) == sorted([LABELS_FILE] + [p.name for p in ds.cloud_files])
    assert sum(p.stat().st_size for p in files) < 3_000_000


def test_shipped_set_is_what_generate_writes(tmp_path):
    generate(tmp_path, seed=0)
    for p in sorted(SHIPPED.iterdir()):
        assert p.read_bytes() == (tmp_path / p.name).read_bytes(), (
            f"{p} differs from generate(seed=0): regenerate it with "
            "`topgrasp learn generate data/samples/grasp_labels`"
        )


# ---------------------------------------------------------------- the format by hand


def test_a_hand_written_folder_with_only_the_required_fields(tmp_path):
    pts = np.array([[0.0, 0.0, 1.0], [0.01, 0.0, 1.0], [np.nan, np.nan, np.nan], [0.0, 0.01, 1.0]])
    write_pcd(tmp_path / "desk.pcd", Cloud(points=pts, index=np.arange(4)))
    doc = {
        "schema": "topgrasp.grasp_labels",
        "version": 1,
        "frame": "cloud",
        "scenes": [
            {
                "cloud": "desk.pcd",
                "grasps": [
                    {"point": [0.0, 0.0, 1.01], "label": [0, 3, 4]},
                    {
                        "point": [0.01, 0.0, 1.0],
                        "label": [-2, 0, 0],
                        "object": "mug",
                        "kind": "cup",
                        "comment": "by hand",
                    },
                ],
            }
        ],
    }
    (tmp_path / LABELS_FILE).write_text(json.dumps(doc))
    import jsonschema

    jsonschema.Draft202012Validator(_schema()).validate(doc)
    ds = load_dataset(tmp_path)
    assert ds.scene_names == ("desk",) and len(ds) == 2
    assert ds.clouds[0].shape == (3, 3)  # the NaN point is left out
    np.testing.assert_allclose(ds.labels, [[0, 0.6, 0.8], [-1, 0, 0]])
    assert ds.objects == (None, "mug") and ds.kinds == (None, "cup")
    assert np.isnan(ds.robot_base).all() and np.isnan(ds.distances()).all()
    assert ds.exact_labels is None


# ---------------------------------------------------------------- bad input


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A valid generated folder of 2 scenes x 5 grasps, to spoil."""
    folder = tmp_path_factory.mktemp("small")
    generate(folder, n_grasps=10, seed=2, objects_per_scene=5)
    return folder


def _edit(doc: dict, where: str, value=None, delete: bool = False) -> None:
    """Set (or delete) doc at a path like 'scenes.0.grasps.1.label'."""
    *parents, last = where.split(".")
    node = doc
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    key = int(last) if isinstance(node, list) else last
    if delete:
        del node[key]
    else:
        node[key] = value


# (edit path, value or "DELETE", what the message must contain besides the file)
BAD_FIELDS = [
    ("schema", "topgrasp.grasps", "schema: expected 'topgrasp.grasp_labels'"),
    ("version", 2, "version: expected 1"),
    ("version", True, "version: expected 1"),
    ("frame", "world", "frame: expected 'cloud'"),
    ("units", "mm", "units: expected 'metres'"),
    ("scenes", [], "scenes: must be a non-empty list"),
    ("scenes", "DELETE", "missing required field 'scenes'"),
    ("extra", 1, "unknown field 'extra'"),
    ("scenes.0.robotbase", [0, 0, 0], "scenes[0]: unknown field 'robotbase'"),
    ("scenes.0.cloud", "DELETE", "scenes[0]: missing required field 'cloud'"),
    ("scenes.0.cloud", "nowhere.ply", "scenes[0].cloud: no such file"),
    ("scenes.0.cloud", "scene_00.xyz", "scenes[0].cloud: 'scene_00.xyz' is not a PLY or PCD"),
    ("scenes.0.cloud", 3, "scenes[0].cloud: must be a non-empty string"),
    ("scenes.1.name", "scene_00", "scenes[1].name: 'scene_00' repeats scenes[0]"),
    ("scenes.0.robot_base", [0, 0], "scenes[0].robot_base: must be a finite 3-vector"),
    ("scenes.0.up", [0, 0, 0], "scenes[0].up: must be a finite non-zero 3-vector"),
    ("scenes.0.grasps", [], "scenes[0].grasps: must be a non-empty list"),
    ("scenes.1.grasps.2.label", [0, 0, 0], "scenes[1].grasps[2].label: must be a finite non-zero"),
    ("scenes.1.grasps.2.label", [1, 0], "scenes[1].grasps[2].label: must be a finite non-zero"),
    ("scenes.1.grasps.2.label", ["1", 0, 0], "scenes[1].grasps[2].label: must be"),
    # too large for a float: refused as it is parsed (naming the file, the number)
    ("scenes.1.grasps.2.label", 1e400, "not valid JSON: 1e400 is too large for a number"),
    ("scenes.1.grasps.2.label", "DELETE", "scenes[1].grasps[2]: missing required field 'label'"),
    ("scenes.1.grasps.2.point", [0, 0, None], "scenes[1].grasps[2].point: must be a finite"),
    ("scenes.1.grasps.2.point", [0.0, 0.0, 5.0], "scenes[1].grasps[2].point: "),
    ("scenes.1.grasps.2.kind", "", "scenes[1].grasps[2].kind: must be a non-empty string"),
    ("scenes.1.grasps.2.synthetic", {"noise_deg": 3}, "scenes[1].grasps[2].synthetic: missing"),
    ("scenes.1.grasps.2.comment", 7, "scenes[1].grasps[2].comment: must be a string"),
]


@pytest.mark.parametrize(
    "where, value, needle", BAD_FIELDS, ids=[f"{w}={v!r}"[:50] for w, v, _ in BAD_FIELDS]
)
def test_bad_fields_are_input_errors_naming_file_and_field(small, tmp_path, where, value, needle):
    folder = tmp_path / "set"
    shutil.copytree(small, folder)
    doc = json.loads((folder / LABELS_FILE).read_text())
    _edit(doc, where, value, delete=value == "DELETE")
    text = json.dumps(doc).replace("Infinity", "1e400")
    (folder / LABELS_FILE).write_text(text)
    with pytest.raises(InputError) as e:
        load_dataset(folder)
    msg = str(e.value)
    assert msg.startswith(f"{folder / LABELS_FILE}: "), msg
    assert needle in msg, msg
    assert "\n" not in msg
    if where.endswith(".point") and value == [0.0, 0.0, 5.0]:
        assert "m from the nearest point of scene_01.ply (at most 0.02 m" in msg
    # The schema refuses the same documents (except what only the loader can check).
    if "no such file" not in needle and not where.endswith(".point") and where != "scenes.1.name":
        import jsonschema

        if value != 1e400:
            assert list(jsonschema.Draft202012Validator(_schema()).iter_errors(doc)), where


def test_a_grasp_point_just_beyond_2_cm_is_refused_and_within_it_accepted(small, tmp_path):
    folder = tmp_path / "set"
    shutil.copytree(small, folder)
    doc = json.loads((folder / LABELS_FILE).read_text())
    ds = load_dataset(folder)
    cloud = ds.clouds[0]
    tree = cKDTree(cloud)
    p = np.array(doc["scenes"][0]["grasps"][0]["point"])
    # Walk away from the cloud towards the camera (the ray is free) until the gap passes
    # 1.5 cm (still accepted), then 2 cm (refused).
    steps = [p * (1.0 - t) for t in np.linspace(0.0, 0.3, 3001)]
    gaps = tree.query(np.array(steps))[0]
    for limit, ok in ((0.015, True), (0.0205, False)):
        q = steps[int(np.argmax(gaps > limit))]
        doc["scenes"][0]["grasps"][0]["point"] = q.tolist()
        (folder / LABELS_FILE).write_text(json.dumps(doc))
        if ok:
            assert np.allclose(load_dataset(folder).points[0], q)
        else:
            with pytest.raises(InputError, match=r"scenes\[0\]\.grasps\[0\]\.point: 0\.02\d m "):
                load_dataset(folder)


@pytest.mark.parametrize(
    "case",
    [
        "no folder",
        "not a folder",
        "no labels.json",
        "not json",
        "NaN",
        "not an object",
        "not utf-8",
    ],
)
def test_bad_files_are_input_errors_naming_the_file(small, tmp_path, case):
    folder = tmp_path / "set"
    shutil.copytree(small, folder)
    labels = folder / LABELS_FILE
    target, needle = folder, str(labels)
    if case == "no folder":
        target, needle = tmp_path / "missing", f"{tmp_path / 'missing'}: no such folder"
    elif case == "not a folder":
        target, needle = labels, f"{labels}: is not a folder"
    elif case == "no labels.json":
        labels.unlink()
        needle = f"{labels}: no such file"
    elif case == "not json":
        labels.write_text(labels.read_text()[:-40])
        needle = f"{labels}: not valid JSON"
    elif case == "NaN":
        labels.write_text(labels.read_text().replace('"label": [', '"label": [NaN, ', 1))
        needle = f"{labels}: not valid JSON: NaN"
    elif case == "not an object":
        labels.write_text("[1, 2, 3]")
        needle = f"{labels}: must be a JSON object, got a list"
    elif case == "not utf-8":
        labels.write_bytes(b'{"schema": "\xff"}')
        needle = f"{labels}: not UTF-8"
    with pytest.raises(InputError) as e:
        load_dataset(target)
    assert str(e.value).startswith(needle), str(e.value)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("case", ["truncated", "empty", "no finite points"])
def test_bad_cloud_files_are_input_errors_naming_the_cloud(small, tmp_path, case):
    folder = tmp_path / "set"
    shutil.copytree(small, folder)
    ply = folder / "scene_01.ply"
    if case == "truncated":
        ply.write_bytes(ply.read_bytes()[:-1000])
    elif case == "empty":
        ply.write_bytes(b"")
    else:
        from topgrasp.io.clouds import write_cloud

        write_cloud(ply, Cloud(points=np.full((4, 3), np.nan), index=np.arange(4)))
    with pytest.raises(InputError) as e:
        load_dataset(folder)
    assert str(e.value).startswith(f"{ply}: "), str(e.value)
    assert "\n" not in str(e.value)
