"""Which plane is the table, and which clusters stand on it (algorithms/support.py)."""

import numpy as np
import pytest

from topgrasp.algorithms import support
from topgrasp.algorithms.columns import in_frame
from topgrasp.algorithms.planes import PlaneFit, fit_plane, plane_frame

UP = np.array([0.0, 0.0, 1.0])  # in these hand-made clouds the sensor looks down -z from above
SENSOR_HEIGHT = 1.0


def sheet(x0, x1, y0, y1, z, step=0.004, noise=0.0015, seed=0):
    """A horizontal rectangle of points at height z, with depth noise."""
    rng = np.random.default_rng(seed)
    xx, yy = np.meshgrid(np.arange(x0, x1, step), np.arange(y0, y1, step))
    pts = np.c_[xx.ravel(), yy.ravel(), np.full(xx.size, z)]
    pts[:, 2] += noise * rng.standard_normal(len(pts))
    return pts - [0.0, 0.0, SENSOR_HEIGHT]  # in the sensor's frame: it sits at the origin


def first_plane(points):
    return fit_plane(points, 0.01, 1000, 0, towards=np.zeros(3))


def test_a_board_a_centimetre_above_the_table_is_a_level_of_its_own():
    table = sheet(-0.4, 0.4, -0.3, 0.3, 0.0)
    board = sheet(-0.15, 0.15, -0.1, 0.1, 0.013, seed=1)
    points = np.r_[table[np.abs(table[:, 0]) > 0.16], board]  # the board hides the table
    levels = support.level_planes(points, first_plane(points), 0.01, 500, 4)
    heights = sorted(SENSOR_HEIGHT - p.offset for p in levels)  # offset = distance below
    assert len(levels) == 2
    assert heights == pytest.approx([0.0, 0.013], abs=0.002)


def test_a_slab_through_a_blob_is_no_surface_and_a_table_is():
    rng = np.random.default_rng(3)
    blob = rng.normal(0.0, 0.1, (30000, 3)) - [0.0, 0.0, 0.8]
    slab = first_plane(blob)
    assert support.behind_share(blob, slab, 0.01) > support.BEHIND_SHARE
    table = sheet(-0.4, 0.4, -0.3, 0.3, 0.0)
    assert support.behind_share(table, first_plane(table), 0.01) < 0.05


def test_a_book_s_top_has_the_table_just_behind_it():
    table = sheet(-0.4, 0.4, -0.3, 0.3, 0.0)
    book = sheet(-0.1, 0.1, -0.08, 0.08, 0.03, seed=2)
    points = np.r_[table, book]
    top = next(
        p
        for p in support.level_planes(points, first_plane(points), 0.01, 500, 4)
        if SENSOR_HEIGHT - p.offset > 0.02
    )
    assert support.behind_share(points, top, 0.01) > support.BEHIND_SHARE


def test_a_plane_far_above_another_makes_that_one_a_floor():
    def plane(height):
        return PlaneFit(UP, -(height - SENSOR_HEIGHT), np.arange(3))

    floor, table, book = plane(-0.74), plane(0.0), plane(0.03)
    assert support.floors([floor, table, book]) == [True, False, False]
    assert support.floors([table, book]) == [False, False]


def test_the_table_is_its_largest_connected_part():
    table = sheet(-0.4, 0.4, -0.3, 0.3, 0.0)
    cabinet_top = sheet(0.5, 0.9, -0.3, 0.3, 0.0, seed=4)  # as high, beyond a 10 cm gap
    points = np.r_[table, cabinet_top]
    frame = plane_frame(UP, np.zeros(3), np.array([1.0, 0.0, 0.0]))
    kept = support.connected(np.arange(len(points)), in_frame(points, frame))
    assert np.array_equal(kept, np.arange(len(table)))


def _scene_with(*parts):
    """Points of a table and of the given clusters, the table's rows, heights and extent."""
    table = sheet(-0.4, 0.4, -0.3, 0.3, 0.0)
    points = np.concatenate([table, *parts])
    rows = np.arange(len(table))
    normal, offset = UP, SENSOR_HEIGHT
    h = support.heights(points, normal, offset)
    frame = plane_frame(normal, np.array([0.0, 0.0, -SENSOR_HEIGHT]), np.array([1.0, 0, 0]))
    starts = np.cumsum([len(table)] + [len(p) for p in parts])
    clusters = [np.arange(a, b) for a, b in zip(starts[:-1], starts[1:])]
    return points, clusters, h, rows, support.extent(points, rows, frame)


def _xy(points, rows, where):
    """The table's points (rows) in its extent's frame, x and y."""
    return in_frame(points[rows], where.frame)


def box_points(x0, x1, y0, y1, z0, z1, step=0.004):
    """The top and the four sides of a box (a sensor seeing it from above and all round)."""
    top = sheet(x0, x1, y0, y1, z1, step, noise=0.0)
    zs = np.arange(z0, z1, step)
    sides = []
    for x in (x0, x1):
        yy, zz = np.meshgrid(np.arange(y0, y1, step), zs)
        sides.append(np.c_[np.full(yy.size, x), yy.ravel(), zz.ravel() - SENSOR_HEIGHT])
    for y in (y0, y1):
        xx, zz = np.meshgrid(np.arange(x0, x1, step), zs)
        sides.append(np.c_[xx.ravel(), np.full(xx.size, y), zz.ravel() - SENSOR_HEIGHT])
    return np.concatenate([top, *sides])


def test_a_box_on_the_table_stands_and_a_box_beyond_its_edge_does_not():
    on = box_points(-0.05, 0.05, -0.05, 0.05, 0.0, 0.08)
    beyond = box_points(0.5, 0.6, -0.05, 0.05, 0.0, 0.08)
    points, clusters, h, rows, where = _scene_with(on, beyond)
    objects, excluded = support.standing_objects(
        points, clusters, h, _xy(points, rows, where), where, 0.015
    )
    assert [len(o) for o in objects] == [len(on)]
    assert len(excluded) == 1 and "beyond the table's edge" in excluded[0][1]


def test_an_arm_hanging_over_the_table_floats_when_the_table_is_seen_beneath_it():
    arm = box_points(-0.2, 0.1, 0.1, 0.18, 0.12, 0.2)
    points, clusters, h, rows, where = _scene_with(arm)  # the table is seen under it
    objects, excluded = support.standing_objects(
        points, clusters, h, _xy(points, rows, where), where, 0.015
    )
    assert objects == [] and "floats above the table" in excluded[0][1]


def test_a_loose_wall_within_an_object_s_footprint_is_part_of_it():
    body = box_points(-0.05, 0.05, -0.05, 0.05, 0.0, 0.08)
    wall = box_points(-0.04, 0.04, -0.04, -0.03, 0.04, 0.07)  # nothing of it near the table
    points, clusters, h, rows, where = _scene_with(body, wall)
    objects, excluded = support.standing_objects(
        points, clusters, h, _xy(points, rows, where), where, 0.015
    )
    assert excluded == [] and [len(o) for o in objects] == [len(body) + len(wall)]


def test_feet_below_the_cluster_height_join_the_object_they_touch():
    body = box_points(-0.05, 0.05, -0.05, 0.05, 0.0105, 0.03)  # what clusters start above
    foot = box_points(-0.05, 0.05, -0.05, 0.05, 0.005, 0.0105)
    far = sheet(0.2, 0.3, 0.2, 0.25, 0.006, noise=0.0)  # as high, but touching nothing
    points, clusters, h, _, _ = _scene_with(body, foot, far)
    grown = support.grow_down(points, [clusters[0]], h, 0.003, 0.01, 0.008)
    assert np.isin(clusters[1][h[clusters[1]] <= 0.01], grown[0]).all()
    assert not np.isin(clusters[2], grown[0]).any()


def test_the_table_s_noise_is_its_points_robust_sigma():
    table = sheet(-0.4, 0.4, -0.3, 0.3, 0.0, noise=0.002)
    h = support.heights(table, UP, SENSOR_HEIGHT)
    assert support.table_noise(h, np.arange(len(h))) == pytest.approx(0.002, rel=0.05)


def _ring_on_table(inside_height):
    """A ring's wall (a bowl's, a roll of tape's: radius 5 to 5.5 cm, 1 to 4 cm high) on a
    noisy table; inside it, points at `inside_height` that the table's plane takes in. Returns
    points, table rows, heights, the table's frame and the wall's rows."""
    table = sheet(-0.3, 0.3, -0.3, 0.3, 0.0)
    inside = sheet(-0.05, 0.05, -0.05, 0.05, inside_height, seed=5)
    rng = np.random.default_rng(6)
    a, r = rng.uniform(0, 2 * np.pi, 6000), rng.uniform(0.05, 0.055, 6000)
    wall = np.c_[r * np.cos(a), r * np.sin(a), rng.uniform(0.01, 0.04, 6000) - SENSOR_HEIGHT]
    table = table[np.hypot(table[:, 0], table[:, 1]) > 0.055]
    inside = inside[np.hypot(inside[:, 0], inside[:, 1]) < 0.05]
    points = np.r_[table, inside, wall]
    rows = np.arange(len(table) + len(inside))
    frame = plane_frame(UP, np.array([0.0, 0.0, -SENSOR_HEIGHT]), np.array([1.0, 0, 0]))
    return (
        points,
        rows,
        support.heights(points, UP, SENSOR_HEIGHT),
        frame,
        np.arange(len(rows), len(points)),
        slice(len(table), len(rows)),
    )


def test_a_container_s_floor_a_few_millimetres_up_is_the_container_s():
    points, rows, h, frame, wall, floor = _ring_on_table(0.004)
    [grown] = support.container_floors(
        points, [wall], h, rows, in_frame(points[rows], frame), frame
    )
    gained = np.setdiff1d(grown, wall)
    # Nothing of the table; of the floor, all but its edge in the cells it shares with the
    # wall (a 5 mm ring of a 5 cm disc: up to 19 % of it).
    assert np.isin(gained, rows[floor]).all()
    assert len(gained) >= 0.8 * len(rows[floor])


def test_the_table_seen_through_a_ring_stays_the_table_s():
    points, rows, h, frame, wall, _ = _ring_on_table(0.0)
    [grown] = support.container_floors(
        points, [wall], h, rows, in_frame(points[rows], frame), frame
    )
    assert np.array_equal(grown, wall)


@pytest.mark.parametrize(
    "xy",
    [
        [[1.0, 2.0]],
        [[0.0, 0.0], [0.0, 0.0]],
        [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]],
        [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.2, 0.2]],
    ],
)
def test_convex_hull_is_the_hull_of_the_points(xy):
    import shapely

    xy = np.array(xy)
    assert support.convex_hull(xy).equals_exact(shapely.MultiPoint(xy).convex_hull, 0.0)


def test_convex_hull_of_many_points_holds_them_all_its_corners_among_them():
    import shapely

    xy = np.random.default_rng(3).normal(size=(500, 2))
    hull = support.convex_hull(xy)
    assert hull.equals_exact(shapely.MultiPoint(xy).convex_hull, 0.0)
    assert shapely.intersects_xy(hull, *xy.T).all()
    corners = shapely.get_coordinates(hull)
    assert (np.abs(corners[:, None] - xy[None]).sum(axis=2).min(axis=1) == 0).all()
