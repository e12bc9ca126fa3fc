"""The fill of dropped points: the image-window answer agrees with the tree's everywhere."""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.voxels import voxel_representatives
from topgrasp.io.original_points import _nearest_kept, _window_nearest, on_original_points
from topgrasp.model import Cloud, ObjectCluster, Scene, Source

WIDTH, HEIGHT = 64, 48
VOXEL = 0.003


def camera_cloud(seed: int = 0) -> np.ndarray:
    """(WIDTH x HEIGHT, 3) points of a pinhole camera over a tilted plane with a box on it,
    depths quantized to 1 mm (as a Kinect's: many equidistant neighbours), some NaN."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.arange(WIDTH), np.arange(HEIGHT))
    z = 0.6 + 0.001 * v + 0.001 * rng.integers(0, 2, size=v.shape)
    z[10:25, 20:40] -= 0.05  # a box: depth edges
    z = np.round(z, 3)
    f = 400.0
    points = np.stack([(u - WIDTH / 2) * z / f, (v - HEIGHT / 2) * z / f, z], axis=-1)
    points = points.reshape(-1, 3)
    points[rng.random(len(points)) < 0.05] = np.nan
    return points


def kept_and_queries(points, crop_z: float | None = None):
    finite = np.isfinite(points).all(axis=1)
    keep = finite if crop_z is None else finite & (points[:, 2] < crop_z)
    cropped = np.flatnonzero(keep)
    index = cropped[voxel_representatives(points[cropped], VOXEL)]
    dropped = finite.copy()
    dropped[index] = False
    return index, np.flatnonzero(dropped)


def test_window_and_tree_agree_on_a_camera_cloud_with_ties_nans_and_a_crop():
    for seed, crop_z in [(0, None), (1, 0.62), (2, None)]:
        points = camera_cloud(seed)
        index, query = kept_and_queries(points, crop_z)
        tree = _nearest_kept(points, index, query, VOXEL, None)
        both = _nearest_kept(points, index, query, VOXEL, (WIDTH, HEIGHT))
        assert np.array_equal(both, tree)
        _, proved = _window_nearest(points, index, points[index], query, VOXEL, WIDTH, HEIGHT)
        assert 0.5 < proved.mean() < 1  # most answered from the window, the ties by the tree
        # cropped points beyond a voxel of every kept point stay without a source
        assert (tree == -1).any() == (crop_z is not None)


def test_a_point_exactly_one_voxel_away_is_filled_and_ties_go_to_the_tree():
    # a 2 x 2 image in binary fractions: every distance below is exact
    voxel = 0.25
    points = np.array([[0.0, 0.0, 1.0], [0.25, 0.0, 1.0], [0.5, 0.0, 1.0], [1.5, 0.0, 1.0]])
    index = np.array([0, 2])
    query = np.array([1, 3])
    tree = _nearest_kept(points, index, query, voxel, None)
    assert tree[1] == -1 and tree[0] in (0, 1)  # point 1 ties kept 0 and kept 2 at 0.25
    found, proved = _window_nearest(points, index, points[index], query, voxel, 2, 2)
    assert not proved[0]  # the tie is the tree's to break
    assert np.array_equal(_nearest_kept(points, index, query, voxel, (2, 2)), tree)
    exactly = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.25], [9.0, 0.0, 1.0], [9.0, 0.0, 1.0]])
    got = _nearest_kept(exactly, np.array([0]), np.array([1]), voxel, (2, 2))
    assert got.tolist() == [0]  # at exactly `voxel`: filled (by the tree, as on the border)
    _, proved = _window_nearest(exactly, np.array([0]), exactly[:1], np.array([1]), voxel, 2, 2)
    assert not proved.any()


def test_points_on_the_camera_plane_go_to_the_tree():
    points = camera_cloud()
    points[5] = [0.01, 0.0, 0.0]  # z == 0: its ray's slope is infinite
    index, query = kept_and_queries(points)
    kept, dropped = np.union1d(index, [5]), query[query != 5]
    tree = _nearest_kept(points, kept, dropped, VOXEL, None)
    assert np.array_equal(_nearest_kept(points, kept, dropped, VOXEL, (WIDTH, HEIGHT)), tree)
    # as a query point it proves nothing
    kept, dropped = index[index != 5], np.union1d(query, [5])
    _, proved = _window_nearest(points, kept, points[kept], dropped, VOXEL, WIDTH, HEIGHT)
    assert not proved[np.searchsorted(dropped, 5)] and proved.any()


def test_on_original_points_unorganized_and_organized_give_the_same_labels():
    points = camera_cloud(3)
    index, _ = kept_and_queries(points)
    objects = (ObjectCluster(id=0, index=np.flatnonzero(points[index, 2] < 0.6)),)

    def scene(width, height):
        cloud = Cloud(points[index], index, width=width, height=height)
        return Scene(source=Source(path="x"), cloud=cloud, objects=objects)

    organized = on_original_points(points, scene(WIDTH, HEIGHT), VOXEL)[0]
    unorganized = on_original_points(points, scene(len(points), 1), VOXEL)[0]
    assert np.array_equal(organized, unorganized)
    assert organized.any()


def test_ties_within_one_class_need_no_tree_and_keep_the_values():
    points = camera_cloud(4)
    index, query = kept_and_queries(points)
    classes = (points[index, 2] < 0.6).astype(np.int64)  # the box and the plane
    tree = _nearest_kept(points, index, query, VOXEL, None)
    with_classes = _nearest_kept(points, index, query, VOXEL, (WIDTH, HEIGHT), classes)
    assert np.array_equal(with_classes >= 0, tree >= 0)
    assert np.array_equal(classes[with_classes[tree >= 0]], classes[tree[tree >= 0]])
    kept = points[index]
    _, alone = _window_nearest(points, index, kept, query, VOXEL, WIDTH, HEIGHT)
    _, grouped = _window_nearest(points, index, kept, query, VOXEL, WIDTH, HEIGHT, classes)
    assert grouped.sum() > alone.sum() and (grouped | ~alone).all()
