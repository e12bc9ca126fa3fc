"""Pictures of one scene (topgrasp.viz) and the `rows` of the grasps document they rely on."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt

from tests.helpers import SAMPLES, run
from topgrasp.config import resolve
from topgrasp.errors import InputError
from topgrasp.io.clouds import read_cloud, write_cloud
from topgrasp.io.original_points import on_original_points
from topgrasp.io.results import decode_rows, encode_rows, scene_document
from topgrasp.model import Cloud
from topgrasp.pipeline import document_scene
from topgrasp.viz.figure import DPI, SIZE, scene_figure
from topgrasp.viz.geometry import (
    MISSING_GREY,
    OBJECT_MIX,
    object_colour,
    point_colours,
    sensor_image,
    sensor_view,
)
from topgrasp.viz.interactive import scene_figure_3d, write_html
from topgrasp.viz.labels import label_cloud

SEED_WORLD = str(SAMPLES / "seed_world.ply")
SEED_PCL = str(SAMPLES.parents[1] / "configs" / "seed-pcl.yaml")


def document(path: str, config: str | None = None, overrides: tuple[str, ...] = ()) -> tuple:
    """(scene, its grasps document through JSON, the cloud as read) of a cached detect run."""
    scene = run(path, config, overrides)
    doc = json.loads(json.dumps(scene_document(scene, resolve(config, overrides).as_dict())))
    return scene, doc, read_cloud(path).cloud


@pytest.fixture(scope="module")
def seed_world():
    scene, doc, cloud = document(SEED_WORLD)
    return scene, doc, cloud, label_cloud(*document_scene(doc, cloud))


def unorganized(cloud: Cloud) -> Cloud:
    """The finite points of an organized cloud as a plain list, as a laser scan might be."""
    finite = cloud.take(np.isfinite(cloud.points).all(axis=1))
    return replace(finite, index=np.arange(len(finite)), width=len(finite), height=1)


# ----------------------------------------------------------------------------- rows


@pytest.mark.parametrize(
    "rows, counts",
    [
        ([2, 3, 4, 6], [2, 3, 1, 1]),
        ([0, 1, 5], [0, 2, 3, 1]),
        ([7], [7, 1]),
        ([], []),
    ],
)
def test_rows_encode_as_alternating_counts(rows, counts):
    assert encode_rows(np.array(rows, dtype=np.int64)) == counts
    assert decode_rows(counts, 10**6).tolist() == rows


def test_rows_round_trip_any_order():
    rows = np.random.default_rng(0).choice(10_000, 3_000, replace=False)
    counts = encode_rows(rows)
    assert all(isinstance(c, int) for c in counts) and min(counts[1:]) > 0
    assert np.array_equal(decode_rows(counts, 10_000), np.sort(rows))


def test_document_rows_are_the_kept_file_rows(seed_world):
    scene, doc, _, _ = seed_world
    assert len(doc["objects"]) == len(scene.objects) >= 3
    for obj, entry in zip(scene.objects, doc["objects"]):
        rows = decode_rows(entry["rows"], scene.source.n_points)
        assert np.array_equal(rows, scene.cloud.index[obj.index])
        assert len(rows) == entry["n_points"]


# ----------------------------------------------------------------------------- labels


@pytest.mark.parametrize(
    "config, voxel",
    [(None, 0.003), (SEED_PCL, None)],
    ids=["default (3 mm voxels)", "seed-pcl (no downsampling)"],
)
def test_labels_from_the_document_are_evaluations(config, voxel):
    scene, doc, cloud = document(SEED_WORLD, config)
    labelled = label_cloud(*document_scene(doc, cloud))
    expected = on_original_points(cloud.points, scene, voxel)[0]
    assert np.array_equal(labelled.objects, expected)
    # The voxel grid's dropped points are filled in; without it there are none to fill.
    kept = sum(len(o.index) for o in scene.objects)
    assert np.count_nonzero(expected) > kept if voxel else np.count_nonzero(expected) == kept
    table = on_original_points(cloud.points, scene, voxel)[1] & (expected == 0)
    assert np.array_equal(labelled.table, table)


def test_labels_refuse_a_cloud_the_document_was_not_made_from(seed_world):
    _, doc, _, _ = seed_world
    other = read_cloud(SAMPLES / "seed_world_banana.ply").cloud
    with pytest.raises(InputError, match="another topgrasp version"):
        label_cloud(*document_scene(doc, other))


# ----------------------------------------------------------------------------- projection


def test_sensor_view_puts_each_point_on_its_pixel(seed_world):
    cloud = seed_world[2]
    camera = sensor_view(cloud)
    finite = np.flatnonzero(np.isfinite(cloud.points).all(axis=1))
    uv = camera(cloud.points[finite])
    assert (camera.width, camera.height) == (640, 480)
    assert np.abs(uv[:, 0] - finite % 640).max() < 0.05
    assert np.abs(uv[:, 1] - finite // 640).max() < 0.05


def test_unorganized_cloud_is_splatted_into_a_camera_at_the_sensor(seed_world):
    _, _, cloud, labelled = seed_world
    flat = unorganized(cloud)
    camera = sensor_view(flat)
    uv = camera(flat.points)
    inside = ((uv >= -0.5) & (uv < [camera.width - 0.5, camera.height - 0.5])).all(axis=1)
    assert inside.mean() > 0.98
    objects = labelled.objects[np.isfinite(cloud.points).all(axis=1)]
    image = sensor_image(flat, point_colours(flat, objects), camera)
    # The camera looks straight down, as the organized cloud's did: most pixels got a point.
    assert np.mean(np.any(image != image[0, 0], axis=2)) > 0.9


# ----------------------------------------------------------------------------- the PNG


def interior_pixel(labelled, k: int) -> tuple[int, int, float]:
    """(u, v, depth): the pixel of object k farthest (depth, in pixels) from any other."""
    cloud = labelled.cloud
    mask = (labelled.objects == k + 1).reshape(cloud.height, cloud.width)
    depth = distance_transform_edt(mask)
    v, u = np.unravel_index(np.argmax(depth), depth.shape)
    return int(u), int(v), float(depth[v, u])


def test_png_shows_each_object_in_its_colour_where_the_sensor_saw_it(seed_world, tmp_path):
    _, doc, cloud, labelled = seed_world
    fig = scene_figure(doc, labelled)
    out = tmp_path / "scene.png"
    fig.savefig(out, format="png")
    import matplotlib.image

    png = matplotlib.image.imread(out)[:, :, :3]
    assert png.shape[:2] == (round(SIZE[1] * DPI), round(SIZE[0] * DPI))
    sensor = fig.axes[0]
    base = point_colours(cloud, np.zeros(len(cloud), np.int64))
    tinted = {
        k: (1 - OBJECT_MIX) * base + OBJECT_MIX * object_colour(k)
        for k in range(len(doc["objects"]))
    }

    def png_at(u, v):
        x, y = sensor.transData.transform((u, v))
        return png[png.shape[0] - 1 - round(y), round(x)]

    # The deepest interior pixel of each object: no outline, contact or finger covers it.
    checked = 0
    for k in range(len(doc["objects"])):
        u, v, depth = interior_pixel(labelled, k)
        if depth < 6:
            continue
        checked += 1
        row = v * cloud.width + u
        got = png_at(u, v)
        assert np.abs(got - tinted[k][row]).max() < 0.08, (k, got, tinted[k][row])
        others = [tinted[j][row] for j in tinted if j != k] + [base[row]]
        assert np.abs(got - tinted[k][row]).sum() < min(np.abs(got - c).sum() for c in others)
    assert checked >= 2
    # A table pixel far from every object keeps the scan's own colour.
    far = distance_transform_edt(~(labelled.objects > 0).reshape(cloud.height, cloud.width))
    table = labelled.table.reshape(cloud.height, cloud.width) & (far > 40)
    v, u = np.argwhere(table)[len(np.argwhere(table)) // 2]
    assert np.abs(png_at(u, v) - base[v * cloud.width + u]).max() < 0.08


def test_the_sensor_view_shows_ids_the_closing_line_in_the_legend_and_no_depth_as_missing(
    seed_world,
):
    _, doc, cloud, labelled = seed_world
    fig = scene_figure(doc, labelled)
    texts = {t.get_text() for t in fig.axes[0].texts}
    assert {str(o["id"]) for o in doc["objects"]} <= texts
    legend = {t.get_text() for t in fig.legends[0].get_texts()}
    assert {"closing line", "no point, or no depth (sensor view)"} <= legend
    # a pixel that keeps a colour but has no depth (a stereo scan's invalid pixels) is missing
    colours = np.full((len(cloud), 3), 0.9)
    points = cloud.points.copy()
    points[0] = np.nan
    image = sensor_image(replace(cloud, points=points), colours, sensor_view(cloud))
    assert np.allclose(image[0, 0], MISSING_GREY) and np.allclose(image[0, 1], 0.9)


def test_a_sparse_unorganized_cloud_spreads_its_points_over_the_empty_pixels(seed_world):
    _, _, cloud, _ = seed_world
    flat = unorganized(cloud)
    sparse = replace(flat, points=flat.points[::40], index=flat.index[::40])
    camera = sensor_view(sparse)
    image = sensor_image(sparse, np.full((len(sparse), 3), 0.9), camera)
    # each point splats up to SPLAT pixels: the picture is mostly filled, not a few dots
    assert np.mean(np.all(np.isclose(image, 0.9), axis=2)) > 0.8


def test_png_of_a_scene_without_table_or_objects(tmp_path):
    rng = np.random.default_rng(0)
    points = np.c_[rng.uniform(-0.3, 0.3, (3000, 2)), rng.uniform(0.5, 0.9, 3000)]
    path = tmp_path / "scatter.ply"
    write_cloud(path, Cloud(points=points, index=np.arange(3000)))
    _, doc, cloud = document(str(path), None, ("table.min_fraction=0.5",))
    assert doc["table"] is None and doc["objects"] == [] and doc["status"].startswith("no_table")
    labelled = label_cloud(*document_scene(doc, cloud))
    assert not labelled.objects.any() and not labelled.table.any()
    scene_figure(doc, labelled).savefig(tmp_path / "scatter.png", format="png")
    assert (tmp_path / "scatter.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ----------------------------------------------------------------------------- the HTML


def test_html_has_a_trace_per_object_and_the_grippers(seed_world, tmp_path):
    _, doc, _, labelled = seed_world
    fig = scene_figure_3d(doc, labelled)
    names = [trace.name for trace in fig.data]
    for obj in doc["objects"]:
        assert f"object {obj['id']}" in names
        trace = fig.data[names.index(f"object {obj['id']}")]
        assert len(trace.x) > 100
    assert {"table", "contacts", "fingers", "hands"} <= set(names)
    n_grasps = sum(len(o["grasps"]) for o in doc["objects"])
    assert len(fig.data[names.index("contacts")].x) == 2 * n_grasps
    assert len(fig.data[names.index("fingers")].x) == 2 * 8 * n_grasps
    out = tmp_path / "scene.html"
    write_html(fig, out)
    text = out.read_text()
    assert all(f'"name":"object {o["id"]}"' in text for o in doc["objects"])
    # plotly.js is embedded (the page works offline), not loaded from its CDN
    assert 'src="https://cdn.plot.ly' not in text and len(text) > 3_000_000
