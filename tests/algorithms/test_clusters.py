"""Euclidean clustering: exactly the connected components of the tolerance graph."""

import numpy as np
import pytest
from scipy.sparse import coo_array
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from topgrasp.algorithms.clusters import euclidean_clusters, pairs_within


def all_pairs_components(points, tolerance):
    """The definition, computed the slow way: every pair within the tolerance is an edge."""
    n = len(points)
    pairs = cKDTree(points).query_pairs(tolerance, output_type="ndarray")
    graph = coo_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def as_partition(groups):
    return sorted(tuple(g.tolist()) for g in groups)


@pytest.mark.parametrize("seed", range(12))
def test_same_clusters_as_all_pairs(seed):
    # Random blobs, chains and scattered points at scales around the tolerance, where a
    # shortcut that missed a pair would split or merge something.
    rng = np.random.default_rng(seed)
    parts = [
        rng.normal(rng.uniform(-0.3, 0.3, 3), rng.uniform(0.005, 0.05), (rng.integers(5, 400), 3))
        for _ in range(rng.integers(1, 8))
    ]
    chain = np.cumsum(rng.normal(0, 0.006, (200, 3)), axis=0)
    points = np.concatenate(parts + [chain, rng.uniform(-0.4, 0.4, (300, 3))])
    tolerance = rng.uniform(0.005, 0.03)
    labels = all_pairs_components(points, tolerance)
    expected = [np.flatnonzero(labels == k) for k in range(labels.max() + 1)]
    got = euclidean_clusters(points, tolerance, 1, len(points))
    assert as_partition(got) == as_partition(expected)


def test_clusters_largest_first_and_size_limits():
    rng = np.random.default_rng(2)
    blobs = [
        rng.normal(c, 0.01, size=(n, 3))
        for c, n in [((0, 0, 0), 300), ((0.5, 0, 0), 500), ((0, 0.5, 0), 200)]
    ]
    pts = np.concatenate(blobs + [np.array([[2.0, 2, 2]])])
    groups = euclidean_clusters(pts, 0.05, 10, 10000)
    assert [len(g) for g in groups] == [500, 300, 200]
    assert set(groups[0]) == set(range(300, 800))
    assert euclidean_clusters(pts, 0.05, 250, 400)[0].tolist() == list(range(300))


def test_two_points_exactly_at_the_tolerance_join_and_just_beyond_split():
    pts = np.array([[0.0, 0, 0], [0.01, 0, 0], [0.0201, 0, 0]])
    assert as_partition(euclidean_clusters(pts, 0.01, 1, 10)) == [(0, 1), (2,)]
    assert euclidean_clusters(np.zeros((0, 3)), 0.01, 1, 10) == []


# --------------------------------------------------------------------------- creases

STEP = 0.003  # the 3 mm cloud the pipeline works on
# The sensor at the origin looks down and forward (+y) at a table 0.8 m below it, so it sees
# the objects' tops and their low-y faces; face() builds in table coordinates and moves there.
OFFSET = np.array([0.0, 0.3, -0.8])
TABLE = np.eye(4)  # the table is z = 0 of the table frame, up is +z
TABLE[:3, 3] = OFFSET


def face(axis, at, lo, hi):
    """Grid points of an axis-aligned rectangle: coordinate `axis` == `at`, the other two
    from lo to hi (pairs, in axis order)."""
    others = [k for k in range(3) if k != axis]
    u = np.arange(lo[0], hi[0] + 1e-9, STEP)
    v = np.arange(lo[1], hi[1] + 1e-9, STEP)
    uu, vv = np.meshgrid(u, v)
    points = np.zeros((uu.size, 3))
    points[:, axis] = at
    points[:, others[0]], points[:, others[1]] = uu.ravel(), vv.ravel()
    return points + OFFSET


def box(x0, x1, y0, y1, z0, z1):
    """The faces of a box the sensor sees: its top and its front (low y), as a scan has them."""
    return np.r_[face(2, z1, (x0, y0), (x1, y1)), face(1, y0, (x0, z0), (x1, z1 - STEP))]


def split(points, clusters=None):
    from topgrasp.algorithms.clusters import split_at_creases

    clusters = [np.arange(len(points))] if clusters is None else clusters
    no_table = np.zeros((0, 2))  # no table seen: nothing floats
    return split_at_creases(
        points,
        clusters,
        TABLE,
        no_table,
        tolerance=0.015,
        radius=0.008,
        max_angle=25.0,
        min_points=100,
        min_share=0.1,
    )


def test_a_concave_crease_is_cut_and_a_convex_edge_is_not():
    from topgrasp.algorithms.clusters import crease_pieces

    floor = face(2, 0.0, (0.003, 0.0), (0.05, 0.05))
    wall = face(0, 0.0, (0.0, 0.003), (0.05, 0.05))  # rising from the floor's edge: concave
    normals = np.r_[np.tile([0, 0, 1.0], (len(floor), 1)), np.tile([1.0, 0, 0], (len(wall), 1))]
    points = np.r_[floor, wall]
    pairs = cKDTree(points).query_pairs(0.008, output_type="ndarray")
    piece, across = crease_pieces(points, normals, pairs, 25.0)
    assert len(set(piece[piece >= 0].tolist())) == 2 and len(across) == 1
    assert len(set(piece[: len(floor)][piece[: len(floor)] >= 0].tolist())) == 1
    down = face(0, 0.0, (0.0, -0.05), (0.05, -0.003))  # falling from the edge: convex
    normals = np.r_[normals[: len(floor)], np.tile([-1.0, 0, 0], (len(down), 1))]
    points = np.r_[floor, down]
    pairs = cKDTree(points).query_pairs(0.008, output_type="ndarray")
    piece, across = crease_pieces(points, normals, pairs, 25.0)
    assert (piece == piece[0]).all() and len(across) == 0


def test_normals_are_the_surfaces_and_face_the_sensor():
    from topgrasp.algorithms.clusters import surface_normals

    top = face(2, 0.05, (0.0, 0.0), (0.05, 0.05))  # seen from above: normal +z
    front = face(1, -0.01, (0.0, 0.0), (0.05, 0.05))  # seen from low y: normal -y
    for points, expected in ((top, [0, 0, 1.0]), (front, [0, -1.0, 0])):
        pairs = cKDTree(points).query_pairs(0.0125, output_type="ndarray")
        normals = surface_normals(points, pairs)
        assert np.allclose(normals, expected, atol=1e-9)


def test_a_box_standing_on_a_box_is_two_objects():
    lower = box(-0.1, 0.1, 0.0, 0.2, 0.0, 0.1)
    upper = box(-0.04, 0.04, 0.06, 0.14, 0.1, 0.16)
    y = lower[:, 1] - OFFSET[1]
    seen_top = ~(
        (np.abs(lower[:, 0]) < 0.04)
        & (y > 0.06)
        & (y < 0.14)
        & np.isclose(lower[:, 2], 0.1 + OFFSET[2])
    )  # the lower top under the upper
    points = np.r_[lower[seen_top], upper]
    truth = np.r_[np.zeros(seen_top.sum(), int), np.ones(len(upper), int)]
    objects = split(points)
    assert len(objects) == 2
    for rows in objects:  # each object is (almost all) one box
        assert np.bincount(truth[rows]).max() / len(rows) > 0.97


def test_one_box_with_a_stripe_missing_stays_one_object():
    whole = box(-0.05, 0.05, 0.0, 0.1, 0.0, 0.08)
    points = whole[np.abs(whole[:, 0]) > 0.005]  # a 1 cm stripe the sensor missed
    assert [len(rows) for rows in split(points)] == [len(points)]


def test_each_cluster_is_split_on_its_own():
    a, b = box(-0.3, -0.2, 0.0, 0.1, 0.0, 0.05), box(0.2, 0.3, 0.0, 0.1, 0.0, 0.05)
    points = np.r_[a, b]
    clusters = [np.arange(len(a)), np.arange(len(a), len(points))]
    assert [r.tolist() for r in split(points, clusters)] == [r.tolist() for r in clusters]


# --------------------------------------------------------------------------- footprints


def disc_wall(cx, cy, radius, height, step=0.003):
    """The top disc and the whole round side of an upright cylinder (table frame, z up)."""
    xx, yy = np.meshgrid(np.arange(-radius, radius, step), np.arange(-radius, radius, step))
    inside = xx**2 + yy**2 <= radius**2
    top = np.c_[xx[inside] + cx, yy[inside] + cy, np.full(inside.sum(), height)]
    a, z = np.meshgrid(np.arange(0, 2 * np.pi, step / radius), np.arange(0.0, height, step))
    side = np.c_[cx + radius * np.cos(a.ravel()), cy + radius * np.sin(a.ravel()), z.ravel()]
    return np.r_[top, side]


def footprint_split(*parts):
    """The parts (table-frame points) as one cluster on a table seen from 1 m above it."""
    from topgrasp.algorithms.clusters import split_footprints

    xx, yy = np.meshgrid(np.arange(-0.3, 0.3, 0.003), np.arange(-0.3, 0.3, 0.003))
    table = np.c_[xx.ravel(), yy.ravel(), np.zeros(xx.size)]
    cluster = np.concatenate(parts)
    points = np.r_[cluster, table] + [0.0, 0.0, -1.0]
    frame = np.eye(4)
    frame[2, 3] = -1.0
    return split_footprints(points, [np.arange(len(cluster))], frame, min_points=100)


def test_tins_of_one_height_rim_to_rim_are_cut_at_their_point_of_contact():
    a, b = disc_wall(0.0, 0.0, 0.033, 0.1), disc_wall(0.066, 0.0, 0.033, 0.1)
    parts = footprint_split(a, b)
    assert len(parts) == 2
    for part in parts:  # each is one tin but for a millimetre of wall at the contact
        assert max(np.mean(part < len(a)), np.mean(part >= len(a))) > 0.98


def bowl_rim(radius=0.08, height=0.05):
    """A bowl's wall seen from the side: two arcs whose ends are lost where it is seen
    edge-on, and nothing of its hollow."""
    a = np.linspace(0, 2 * np.pi, 400)
    a = a[np.abs(np.sin(a)) < 0.9]
    ring = np.c_[radius * np.cos(a), radius * np.sin(a), np.zeros(len(a))]
    return np.concatenate([ring + [0.0, 0.0, z] for z in np.arange(0.0, height, 0.003)])


ONE_OBJECT = {
    "box": lambda: box(-0.05, 0.05, -0.03, 0.03, 0.0, 0.06) - OFFSET,
    "L": lambda: (
        np.r_[box(-0.06, 0.06, -0.05, -0.01, 0.0, 0.04), box(-0.06, -0.02, -0.01, 0.06, 0.0, 0.04)]
        - OFFSET
    ),
    "bowl": bowl_rim,
}


@pytest.mark.parametrize("name", ONE_OBJECT)
def test_one_object_s_footprint_is_never_cut(name):
    assert len(footprint_split(ONE_OBJECT[name]())) == 1


def test_pairs_within_are_every_pair_that_close_once():
    points = np.random.default_rng(4).uniform(0, 0.1, (600, 3))
    pairs = pairs_within(points, 0.01)
    gaps = np.linalg.norm(points[:, None] - points[None], axis=2)
    i, j = np.nonzero(np.triu(gaps <= 0.01, k=1))
    assert (pairs[:, 0] < pairs[:, 1]).all()
    assert sorted(map(tuple, pairs.tolist())) == sorted(zip(i.tolist(), j.tolist()))
