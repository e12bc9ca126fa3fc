"""Tests of the synthetic scene generator: geometry, frames, labels, noise, ground truth."""

from __future__ import annotations

import json
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import shapely

from topgrasp.synth import shapes as S
from topgrasp.synth.meshes import signed_volume
from topgrasp.synth.render import NO_NOISE, Camera, Noise, object_label, render_scene
from topgrasp.synth.scenes import SCENES, clutter_objects, write_samples

H_SEED = 0.985  # the report's camera height above the table


@pytest.fixture(scope="module")
def bundled():
    """Every bundled scene rendered once with seed 0: name -> (cloud, gt)."""
    return {name: make(0) for name, make in SCENES.items()}


def _world(cloud, gt):
    """(N, 3) the cloud's points in the world frame, via the ground truth's camera pose."""
    pose = np.array(gt["camera"]["pose"]["matrix"])
    return cloud.points @ pose[:3, :3].T + pose[:3, 3]


def _angle_deg(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = abs(a @ b) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.degrees(np.arccos(min(1.0, c))))


# ---------------------------------------------------------------- shapes


ALL_SHAPES = [
    S.cylinder(),
    S.can(),
    S.box(0.1, 0.06, 0.04),
    S.bowl(),
    S.mug(),
    S.banana(),
    S.lshape(),
    S.table(),
]


@pytest.mark.parametrize("shape", ALL_SHAPES, ids=lambda s: s.type)
def test_meshes_are_closed_outward_and_stand_on_the_table(shape):
    t = shape.triangles
    edges = Counter(map(tuple, np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])))
    # Closed and consistently oriented: every directed edge once, its reverse once.
    assert all(n == 1 and edges.get(e[::-1]) == 1 for e, n in edges.items())
    assert signed_volume(shape.vertices, t) > 0
    if shape.type != "table":
        assert shape.vertices[:, 2].min() == pytest.approx(0.0, abs=1e-12)
        assert shape.vertices[:, 2].max() == pytest.approx(shape.top_height, abs=1e-12)


def test_can_dimensions():
    can = S.can()
    v = can.vertices
    assert np.hypot(v[:, 0], v[:, 1]).max() == pytest.approx(0.034)
    assert v[:, 2].max() == pytest.approx(0.123)
    lid = v[np.isclose(v[:, 2], 0.123)]
    assert np.hypot(lid[:, 0], lid[:, 1]).max() == pytest.approx(0.0265)


def test_banana_has_the_reports_bounding_box():
    v = S.banana().vertices
    np.testing.assert_allclose(v.max(axis=0) - v.min(axis=0), [0.175, 0.077, 0.058], atol=1e-3)


def test_bowl_inside_is_lower_than_its_rim():
    b = S.bowl(0.098, 0.035, 0.004)
    v = b.vertices
    r = np.hypot(v[:, 0], v[:, 1])
    assert v[r < 0.098 - 0.004 - 1e-9, 2].max() < 0.035  # nothing inside reaches the rim
    rim = np.isclose(v[:, 2], 0.035)
    assert r[rim].min() == pytest.approx(0.094) and r[rim].max() == pytest.approx(0.098)


def test_mug_handle_sticks_out_below_the_rim():
    m = S.mug(0.04, 0.095, 0.004, 0.03)
    v = m.vertices
    assert v[:, 0].max() == pytest.approx(0.04 + 0.03, abs=1e-3)
    assert v[np.hypot(v[:, 0], v[:, 1]) > 0.0401, 2].max() < 0.095
    assert m.footprint().bounds[2] == pytest.approx(0.07, abs=1e-3)


def test_lshape_outline_is_concave_with_its_origin_outside():
    poly = shapely.Polygon(S.lshape(0.12, 0.10, 0.04).top_outline[0])
    assert poly.area == pytest.approx(0.12 * 0.04 + 0.06 * 0.04)
    assert poly.convex_hull.area > poly.area * 1.2
    assert not poly.contains(shapely.Point(0, 0))


# ---------------------------------------------------------------- camera and rendering


def test_straight_down_camera_convention():
    cam = Camera.looking_down(1.0)
    np.testing.assert_allclose(
        cam.to_camera(np.array([[0.1, 0.2, 0.3]])), [[0.1, -0.2, 0.7]], atol=1e-12
    )
    np.testing.assert_allclose(cam.to_world(cam.to_camera(np.array([[1.0, 2, 3]]))), [[1, 2, 3]])


def test_empty_table_straight_down_lies_at_the_camera_height():
    cam = Camera.looking_down(H_SEED)
    sigma = 0.0015 * H_SEED**2
    cloud, gt = render_scene([], cam, Noise(0.0015, 0.0), seed=3)
    assert cloud.width == 640 and cloud.height == 480 and len(cloud) == 640 * 480
    np.testing.assert_array_equal(cloud.index, np.arange(640 * 480))
    z = cloud.points[cloud.labels == 1, 2]
    assert len(z) > 200_000  # the 1.0 x 0.8 m table fills most of the 1.14 x 0.85 m view
    assert np.all(np.abs(z - H_SEED) < 6 * sigma)
    assert abs(z.mean() - H_SEED) < 1e-4
    assert z.std() == pytest.approx(sigma, rel=0.03)
    # Some floor shows around the table, 0.515 m further down.
    floor = np.isfinite(cloud.points[:, 2]) & (cloud.labels == 0)
    assert np.all(np.abs(cloud.points[floor, 2] - (H_SEED + 0.515)) < 0.02)
    exact, _ = render_scene([], cam, NO_NOISE)
    assert np.abs(exact.points[exact.labels == 1, 2] - H_SEED).max() < 1e-9
    assert gt["table"]["plane_camera"]["normal"] == pytest.approx([0, 0, -1])
    assert gt["table"]["plane_camera"]["offset"] == pytest.approx(H_SEED)


def test_noiseless_can_lid_is_exactly_the_analytic_disc():
    cam = Camera.looking_down(H_SEED)
    cloud, gt = render_scene([S.can().at(0.02, -0.01)], cam, NO_NOISE)
    w = _world(cloud, gt)
    can = w[cloud.labels == 20]
    assert can[:, 2].max() < 0.123 + 1e-6
    lid = can[can[:, 2] > 0.1225]  # the shoulder ends at 0.120, the neck is vertical
    assert np.abs(lid[:, 2] - 0.123).max() < 1e-6
    r = np.hypot(lid[:, 0] - 0.02, lid[:, 1] + 0.01)
    assert r.max() < 0.0265 + 1e-6
    assert r.max() > 0.0265 - 0.002  # the lid's pixels reach its edge
    pixel = (H_SEED - 0.123) / cam.fx  # metres per pixel on the lid
    assert len(lid) == pytest.approx(np.pi * 0.0265**2 / pixel**2, rel=0.03)
    top = gt["objects"][0]["top"]
    assert top["height"] == 0.123 and top["circle"]["radius"] == 0.0265
    assert top["circle"]["center"] == [0.02, -0.01]


def test_a_print_colours_where_its_pattern_says_and_the_ground_truth_names_it():
    box = S.box(0.1, 0.06, 0.08, color=(200, 40, 40)).printed("lid", (20, 200, 20))
    cloud, gt = render_scene([box.at(0.0, 0.0, 0.3)], Camera.oblique(0.8, 45.0), NO_NOISE)
    w = _world(cloud, gt)
    on = cloud.labels == 20
    green = cloud.colors[:, 1] > cloud.colors[:, 0]
    assert np.all(w[on & green][:, 2] > 0.08 - 0.012 - 1e-6)  # the lid: the top 12 mm
    assert np.all(w[on & ~green][:, 2] < 0.08 - 0.012 + 1e-6)
    assert (on & green).sum() > 100 and (on & ~green).sum() > 100
    assert gt["objects"][0]["print"] == {"pattern": "lid", "color": [20, 200, 20]}
    with pytest.raises(ValueError, match="no pattern 'dots'"):
        box.printed("dots", (0, 0, 0))


def test_box_of_known_size_and_yaw_matches_its_outline():
    yaw = np.radians(30)
    cam = Camera.oblique(0.7, 30.0, azimuth_deg=20.0)
    cloud, gt = render_scene([S.box(0.12, 0.05, 0.04).at(0.05, 0.03, yaw)], cam, NO_NOISE)
    w = _world(cloud, gt)
    top = w[(cloud.labels == 20) & (np.abs(w[:, 2] - 0.04) < 1e-9)]
    outline = shapely.Polygon(gt["objects"][0]["top"]["outline"]["exterior"])
    assert outline.area == pytest.approx(0.12 * 0.05)
    corner = np.array([0.05, 0.03]) + [
        0.06 * np.cos(yaw) - 0.025 * np.sin(yaw),
        0.06 * np.sin(yaw) + 0.025 * np.cos(yaw),
    ]
    assert np.min(np.linalg.norm(np.array(outline.exterior.coords) - corner, axis=1)) < 1e-12
    assert np.all(shapely.contains_xy(outline.buffer(1e-9), top[:, 0], top[:, 1]))
    hull = shapely.MultiPoint(top[:, :2]).convex_hull
    assert hull.area > 0.95 * outline.area  # the points fill the top face


def test_labels_match_geometry():
    cam = Camera.oblique(0.8, 40.0)
    objects = clutter_objects()
    cloud, gt = render_scene(objects, cam, NO_NOISE)
    w = _world(cloud, gt)
    finite = np.isfinite(cloud.points[:, 0])
    assert np.all(cloud.labels[~finite] == 0) and np.all(cloud.colors[~finite] == 0)
    table = cloud.labels == 1
    assert np.abs(w[table, 2]).max() < 1e-9
    assert np.abs(w[table, :2]).max(axis=0) == pytest.approx([0.5, 0.4], abs=0.01)
    floor = finite & (cloud.labels == 0)
    assert floor.sum() > 1000 and np.abs(w[floor, 2] + 0.515).max() < 1e-9
    for k, (shape, o) in enumerate(zip(objects, gt["objects"])):
        pts = w[cloud.labels == object_label(k)]
        assert o["label"] == 20 + 10 * k and o["n_points"] == len(pts) > 100
        assert pts[:, 2].min() > -1e-9  # above the table
        assert pts[:, 2].max() < shape.top_height + 1e-9
        fp = shapely.Polygon(o["footprint"]["exterior"]).buffer(1e-6)
        assert np.all(shapely.contains_xy(fp, pts[:, 0], pts[:, 1]))


def test_oblique_table_plane_is_the_analytic_one():
    cam = Camera.oblique(0.8, 40.0, azimuth_deg=30.0)
    cloud, gt = render_scene([S.box(0.1, 0.1, 0.1).at(0.0, 0.0, 0.3)], cam, Noise(), seed=1)
    p = cloud.points[cloud.labels == 1]
    centre = p.mean(axis=0)
    normal = np.linalg.svd(p - centre, full_matrices=False)[2][-1]  # least squares
    plane = gt["table"]["plane_camera"]
    assert _angle_deg(normal, plane["normal"]) < 0.5
    assert _angle_deg(plane["normal"], cam.rotation.T @ [0, 0, 1]) < 1e-9
    assert _angle_deg(plane["normal"], [0, 0, 1]) == pytest.approx(40.0)  # not a camera axis
    assert np.dot(plane["normal"], -centre) > 0  # points towards the camera
    assert abs(np.dot(plane["normal"], centre) + plane["offset"]) < 1e-3
    assert plane["offset"] == pytest.approx(0.8 * np.cos(np.radians(40)))


def test_same_seed_gives_bit_identical_clouds():
    cam = Camera.oblique(0.8, 40.0)
    objects = [S.can().at(0.0, 0.0), S.bowl().at(0.15, 0.0)]
    a, ga = render_scene(objects, cam, Noise(), seed=7)
    b, gb = render_scene(objects, cam, Noise(), seed=7)
    c, _ = render_scene(objects, cam, Noise(), seed=8)
    assert np.array_equal(a.points, b.points, equal_nan=True)
    assert np.array_equal(a.labels, b.labels) and np.array_equal(a.colors, b.colors)
    assert json.dumps(ga, sort_keys=True) == json.dumps(gb, sort_keys=True)
    assert not np.array_equal(a.points, c.points, equal_nan=True)


def test_dropout_fraction():
    cam = Camera.looking_down(H_SEED)
    objects = [S.can().at(0.0, 0.0)]
    full, _ = render_scene(objects, cam, Noise(0.0015, 0.0), seed=5)
    holed, gt = render_scene(objects, cam, Noise(0.0015, 0.005), seed=5)
    seen = np.isfinite(full.points[:, 0])
    kept = np.isfinite(holed.points[:, 0])
    assert not np.any(kept & ~seen)
    # 0.5 % of ~307 000 pixels: the binomial's standard deviation is 0.013 %.
    assert (seen & ~kept).sum() / seen.sum() == pytest.approx(0.005, abs=0.0007)
    # Dropout removes points and changes nothing else.
    assert np.array_equal(full.points[kept], holed.points[kept])
    assert gt["cloud"]["n_valid"] == kept.sum()


def test_render_time():
    cam = Camera.oblique(0.8, 40.0)
    objects = clutter_objects()
    render_scene(objects, cam)  # import open3d outside the timing
    t = time.perf_counter()
    render_scene(objects, cam)
    assert time.perf_counter() - t < 2.0


# ---------------------------------------------------------------- bundled scenes


def test_bundled_scenes_have_every_object_visible(bundled):
    assert {"seed_world", "seed_world_banana", "clutter"} <= set(bundled)
    for name, (cloud, gt) in bundled.items():
        assert gt["name"] == name
        for o in gt["objects"]:
            assert o["n_points"] > 100, (name, o["name"])
            assert o["n_points"] == np.count_nonzero(cloud.labels == o["label"])
        assert gt["table"]["n_points"] == np.count_nonzero(cloud.labels == 1)


def test_seed_world_is_the_reports_world(bundled):
    cloud, gt = bundled["seed_world"]
    cam = gt["camera"]
    assert (cam["width"], cam["height"]) == (640, 480)
    assert cam["fx"] == pytest.approx(554.26, abs=0.01) and cam["fy"] == cam["fx"]
    assert (cam["cx"], cam["cy"]) == (319.5, 239.5)
    assert cam["position_world"] == [0.0, 0.0, 0.985]
    assert gt["noise"]["sigma_at_1m"] == 0.0015 and gt["noise"]["dropout"] == 0.005
    objs = {o["type"]: o for o in gt["objects"]}
    assert objs["can"]["pose"]["x"] == 0 and objs["can"]["pose"]["y"] == 0
    assert objs["can"]["params"]["radius"] * 2 == pytest.approx(0.068)
    assert objs["box"]["params"] == {"sx": 0.1, "sy": 0.1, "sz": 0.1}
    assert objs["box"]["pose"]["y"] == 0.15
    assert objs["bowl"]["pose"]["y"] == -0.15
    assert objs["bowl"]["top"]["circle"]["radius"] == 0.098
    assert objs["bowl"]["top"]["height"] == 0.035
    w = _world(cloud, gt)
    rim = w[(cloud.labels == objs["bowl"]["label"]) & (w[:, 2] > 0.030)]
    assert np.hypot(rim[:, 0], rim[:, 1] + 0.15).max() < 0.098 + 0.005
    banana = {o["type"]: o for o in bundled["seed_world_banana"][1]["objects"]}["banana"]
    assert banana["pose"]["y"] == -0.15


def test_clutter_layout(bundled):
    cloud, gt = bundled["clutter"]
    assert len(gt["objects"]) >= 10
    assert {"box", "cylinder", "bowl", "mug", "banana", "lshape", "can"} <= {
        o["type"] for o in gt["objects"]
    }
    fps = [shapely.Polygon(o["footprint"]["exterior"]) for o in gt["objects"]]
    gaps = [a.distance(b) for i, a in enumerate(fps) for b in fps[i + 1 :]]
    assert min(gaps) > 0.015  # nothing touches
    assert sum(g < 0.03 for g in gaps) >= 3  # but some are too close for a finger
    table = shapely.box(-0.5, -0.4, 0.5, 0.4)
    assert all(table.contains(f) for f in fps)
    normal = gt["table"]["plane_camera"]["normal"]
    assert _angle_deg(normal, [0, 0, 1]) == pytest.approx(40.0)


def test_ground_truth_round_trips_through_json(bundled):
    for _, gt in bundled.values():
        assert json.loads(json.dumps(gt)) == gt
        assert gt["schema"] == "topgrasp.ground_truth" and gt["version"] == 1


def test_write_samples_writes_readable_files(tmp_path):
    from topgrasp.io.clouds import read_cloud

    paths = write_samples(tmp_path, seed=0, names=["seed_world"])
    assert [p.name for p in paths] == ["seed_world.ply", "seed_world.gt.json"]
    cloud, gt = SCENES["seed_world"](0)
    back = read_cloud(paths[0]).cloud
    assert (back.width, back.height) == (640, 480)
    # samples are stored as float32, as a depth camera delivers them
    assert np.array_equal(back.points, cloud.points.astype(np.float32), equal_nan=True)
    assert np.array_equal(back.labels, cloud.labels)
    assert np.array_equal(back.colors, cloud.colors)
    assert json.loads(paths[1].read_text()) == gt


def test_ground_truth_and_bundled_sidecars_follow_the_shipped_schema(bundled):
    import jsonschema

    from topgrasp.io.results import schema

    validator = jsonschema.Draft202012Validator(schema("ground_truth"))
    for _, gt in bundled.values():
        validator.validate(gt)
    samples = Path(__file__).resolve().parents[2] / "data" / "samples"
    sidecars = sorted(samples.glob("*.gt.json"))
    assert len(sidecars) >= 4
    for path in sidecars:
        validator.validate(json.loads(path.read_text()))
    broken = json.loads(sidecars[0].read_text())
    del broken["objects"][0]["label"]
    assert not validator.is_valid(broken)


def test_the_bundled_samples_are_what_synth_writes_now(tmp_path):
    """data/samples is `topgrasp synth -o data/samples` (`make samples`): a change to the
    scenes or their ground truth must regenerate it. The clouds byte for byte; the ground
    truth's numbers to 1e-9 relative (its outlines come out of GEOS and numpy's BLAS, whose
    last bits differ between CPUs)."""
    samples = Path(__file__).resolve().parents[2] / "data" / "samples"
    for path in write_samples(tmp_path, seed=0):
        stale = f"data/samples/{path.name} is out of date: run `make samples`"
        bundled = samples / path.name
        if path.suffix == ".json":
            assert_same_numbers(
                json.loads(path.read_text()), json.loads(bundled.read_text()), stale
            )
        else:
            assert path.read_bytes() == bundled.read_bytes(), stale


def assert_same_numbers(got, want, message: str) -> None:
    """Equal JSON values, floats to 1e-9 relative (1e-12 absolute)."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and got.keys() == want.keys(), message
        for key in want:
            assert_same_numbers(got[key], want[key], f"{message} ({key})")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), message
        for a, b in zip(got, want):
            assert_same_numbers(a, b, message)
    elif isinstance(want, float):
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12), message
    else:
        assert got == want, message
