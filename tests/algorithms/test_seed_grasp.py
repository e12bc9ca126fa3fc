"""The report's grasp points on known outlines, and the cases where its code crashed."""

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box
from shapely.geometry.polygon import orient

from topgrasp.algorithms.hull import outline
from topgrasp.algorithms.seed_grasp import (
    OPPOSITE_MODES,
    SeedContacts,
    grasp_center,
    outward_normal,
    seed_grasp,
)
from topgrasp.model import Failed

ON = 1e-9  # metres: a contact this close to the boundary is on it


def on_boundary(poly, p):
    return poly.boundary.distance(Point(p)) < ON


def assert_outward(poly, contacts):
    for p, n in zip(contacts.contacts, contacts.normals):
        assert np.linalg.norm(n) == pytest.approx(1.0)
        assert not poly.contains(Point(p + 1e-4 * n))  # a step along it leaves the material
        assert poly.contains(Point(p - 1e-4 * n))  # and one against it enters


def assert_valid_grasp(poly, center, contacts):
    assert isinstance(contacts, SeedContacts)
    assert contacts.contacts.shape == contacts.normals.shape == (2, 2)
    assert all(on_boundary(poly, p) for p in contacts.contacts)
    assert_outward(poly, contacts)
    # Both fingers close through material only (the report's banana grasp did not).
    segment = LineString(contacts.contacts)
    assert poly.buffer(ON).covers(segment)
    assert poly.contains(Point(center))


def thick_arc(r_in=0.08, r_out=0.11, start=20.0, stop=160.0, n=120):
    """A banana-like thick circular arc; its centroid lies outside it."""
    t = np.radians(np.linspace(start, stop, n))
    outer = np.c_[r_out * np.cos(t), r_out * np.sin(t)]
    inner = np.c_[r_in * np.cos(t[::-1]), r_in * np.sin(t[::-1])]
    return Polygon(np.r_[outer, inner])


L_SHAPE = shapely.union(box(0, 0, 0.1, 0.02), box(0, 0, 0.02, 0.1))
RING = Point(0, 0).buffer(0.09, quad_segs=64).difference(Point(0, 0).buffer(0.06, quad_segs=64))
COMB = shapely.union_all(
    [box(0, 0, 0.1, 0.02)] + [box(x, 0, x + 0.02, 0.1) for x in (0.0, 0.04, 0.08)]
)


def centroid(poly):
    return np.array(poly.centroid.coords[0])


@pytest.mark.parametrize("opposite", OPPOSITE_MODES)
@pytest.mark.parametrize("r", [0.0265, 0.05])
def test_disk_gives_its_diameter_and_antipodal_normals(opposite, r):
    disk = Point(0.3, -0.2).buffer(r, quad_segs=64)
    center = grasp_center(disk, centroid(disk), "centroid")
    g = seed_grasp(disk, center, opposite)
    assert_valid_grasp(disk, center, g)
    assert g.width == pytest.approx(2 * r, rel=1e-3)
    assert g.normals[0] @ g.normals[1] == pytest.approx(-1.0, abs=1e-4)
    radial = (g.contacts[0] - center) / np.linalg.norm(g.contacts[0] - center)
    assert g.normals[0] @ radial == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("opposite", OPPOSITE_MODES)
def test_disk_from_a_noisy_point_cloud(opposite):
    # The pipeline's path: points -> pcl outline -> mean of the points as centre -> contacts.
    rng = np.random.default_rng(7)
    xs = np.arange(-0.03, 0.03 + 1e-12, 0.0018)
    x, y = np.meshgrid(xs, xs)
    pts = np.c_[x.ravel(), y.ravel()]
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) <= 0.0265]
    pts = pts + rng.normal(0, 3e-4, pts.shape)
    poly = outline(pts, "pcl", radius=0.1)
    center = grasp_center(poly, pts.mean(axis=0), "centroid")
    g = seed_grasp(poly, center, opposite)
    assert_valid_grasp(poly, center, g)
    assert g.width == pytest.approx(2 * 0.0265, rel=0.05)
    assert g.normals[0] @ g.normals[1] < -0.95


@pytest.mark.parametrize("opposite", OPPOSITE_MODES)
def test_square_grasps_across_edge_midpoints(opposite):
    # A real hull has a vertex every few millimetres along each side.
    square = shapely.segmentize(box(0, 0, 0.1, 0.1), 0.002)
    center = grasp_center(square, centroid(square), "centroid")
    g = seed_grasp(square, center, opposite)
    assert_valid_grasp(square, center, g)
    midpoints = np.array([[0.05, 0.0], [0.1, 0.05], [0.05, 0.1], [0.0, 0.05]])
    assert np.min(np.linalg.norm(midpoints - g.contacts[0], axis=1)) < 1e-12
    assert g.width == pytest.approx(0.1)
    assert np.abs(g.normals[0]).max() == pytest.approx(1.0)  # along an axis
    assert g.normals[0] @ g.normals[1] == pytest.approx(-1.0)


def test_bare_square_ray_contact_0_is_mid_edge_but_nearest_vertex_takes_corners():
    # The ray variant, like the report's shapely code, takes the nearest point of the ring;
    # the PCL variant only knows the hull's points, here the four corners.
    square = box(0, 0, 0.1, 0.1)
    ray = seed_grasp(square, [0.05, 0.05], "ray")
    assert ray.width == pytest.approx(0.1)
    vertex = seed_grasp(square, [0.05, 0.05], "nearest_vertex")
    assert vertex.width == pytest.approx(0.1 * np.sqrt(2))
    assert np.abs(vertex.normals).max() == pytest.approx(np.sqrt(0.5))  # corner bisectors
    assert_outward(square, vertex)


@pytest.mark.parametrize(
    "poly", [L_SHAPE, shapely.segmentize(L_SHAPE, 0.001)], ids=["sparse", "dense"]
)
@pytest.mark.parametrize("opposite", OPPOSITE_MODES)
def test_l_shape_centroid_outside_fails_but_auto_grasps(poly, opposite):
    c = centroid(poly)
    assert not poly.contains(Point(c))
    failed = grasp_center(poly, c, "centroid")
    assert isinstance(failed, Failed) and failed.reason == "centroid outside outline"
    center = grasp_center(poly, c, "auto")
    assert poly.contains(Point(center))
    g = seed_grasp(poly, center, opposite)
    assert_valid_grasp(poly, center, g)
    assert g.width <= 0.02 * np.sqrt(2) + 1e-9  # across an arm, or the corner diagonally


@pytest.mark.parametrize("opposite", OPPOSITE_MODES)
def test_banana_auto_centre_grasps_across_the_arc(opposite):
    banana = thick_arc()
    c = centroid(banana)
    assert isinstance(grasp_center(banana, c, "centroid"), Failed)
    center = grasp_center(banana, c, "auto")
    g = seed_grasp(banana, center, opposite)
    assert_valid_grasp(banana, center, g)
    assert g.width == pytest.approx(0.03, rel=0.05)  # the arc's thickness


@pytest.mark.parametrize("opposite", OPPOSITE_MODES)
def test_ring_contact_1_on_the_hole(opposite):
    # A centre on the rim: contact 0 on the outer circle, contact 1 on the hole's circle,
    # its normal pointing out of the material, into the hole.
    g = seed_grasp(RING, [0.0, 0.075], opposite)
    assert_valid_grasp(RING, [0.0, 0.075], g)
    assert RING.exterior.distance(Point(g.contacts[0])) < ON
    assert RING.interiors[0].distance(Point(g.contacts[1])) < ON
    assert g.width == pytest.approx(0.03, rel=1e-3)
    assert np.hypot(*(g.contacts[1] + 1e-4 * g.normals[1])) < 0.06
    assert g.normals[1] @ [0.0, -1.0] == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("opposite", OPPOSITE_MODES)
def test_ring_centroid_is_in_the_hole(opposite):
    assert grasp_center(RING, [0.0, 0.0], "centroid").reason == "centroid outside outline"
    center = grasp_center(RING, [0.0, 0.0], "auto")
    g = seed_grasp(RING, center, opposite)
    assert_valid_grasp(RING, center, g)
    assert RING.interiors[0].distance(Point(g.contacts[1])) < ON
    # A hole-filled outline (the report's bowl) grasps the outer rim across the centre.
    bowl = Polygon(RING.exterior)
    g = seed_grasp(bowl, grasp_center(bowl, [0.0, 0.0], "centroid"), opposite)
    assert g.width == pytest.approx(0.18, rel=1e-3)


def test_ray_crossing_the_boundary_several_times_takes_the_first_exit():
    center = np.array([0.008, 0.06])  # in the comb's first tooth, nearer its left side
    ray = LineString([center, center + [0.2, 0.0]])
    crossings = COMB.boundary.intersection(ray)
    assert crossings.geom_type == "MultiPoint" and len(crossings.geoms) >= 3
    g = seed_grasp(COMB, center, "ray")
    assert_valid_grasp(COMB, center, g)
    assert np.allclose(g.contacts, [[0.0, 0.06], [0.02, 0.06]])
    assert np.allclose(g.normals, [[-1.0, 0.0], [1.0, 0.0]])


def test_ray_grazing_a_vertex_does_not_stop_there():
    # A V-notch from the top whose tip touches the ray: the ray stays in the material.
    notched = Polygon(
        [(0, 0), (0.1, 0), (0.1, 0.1), (0.08, 0.1), (0.07, 0.05), (0.06, 0.1), (0, 0.1)]
    )
    g = seed_grasp(notched, [0.02, 0.05], "ray")
    assert np.allclose(g.contacts, [[0.0, 0.05], [0.1, 0.05]])


def test_ray_along_an_edge():
    # The ray runs along the notch's floor from its start: an intersection that is a line.
    stepped = Polygon([(0, 0), (0.1, 0), (0.1, 0.05), (0.05, 0.05), (0.05, 0.1), (0, 0.1)])
    g = seed_grasp(stepped, [0.025, 0.05], "ray")
    assert isinstance(g, SeedContacts)
    assert all(on_boundary(stepped, p) for p in g.contacts)
    assert_outward(stepped, g)


@pytest.mark.parametrize("opposite", OPPOSITE_MODES)
def test_degenerate_cases_fail_with_a_reason(opposite):
    square = box(0, 0, 0.1, 0.1)
    corner = seed_grasp(square, [0.0, 0.0], opposite)
    assert isinstance(corner, Failed) and corner.reason == "contact 0 coincides with centre"
    outside = seed_grasp(square, [0.2, 0.05], opposite)
    assert outside.reason == "centre outside outline"
    assert isinstance(seed_grasp(square, [np.nan, 0.0], opposite), Failed)
    assert isinstance(seed_grasp(Polygon(), [0.0, 0.0], opposite), Failed)
    two = MultiPolygon([box(0, 0, 1, 1), box(2, 0, 3, 1)])
    assert isinstance(seed_grasp(two, [0.5, 0.5], opposite), Failed)
    assert isinstance(grasp_center(two, [0.5, 0.5], "auto"), Failed)
    assert isinstance(grasp_center(square, [np.inf, 0.0], "auto"), Failed)
    assert isinstance(seed_grasp(square, Failed("upstream"), opposite), Failed)


def test_ray_on_the_edge_coincides():
    assert (
        seed_grasp(box(0, 0, 0.1, 0.1), [0.1, 0.05], "ray").reason
        == "contact 0 coincides with centre"
    )


def test_unknown_modes_raise():
    with pytest.raises(ValueError):
        grasp_center(box(0, 0, 1, 1), [0.5, 0.5], "middle")
    with pytest.raises(ValueError):
        seed_grasp(box(0, 0, 1, 1), [0.5, 0.5], "kdtree")


@pytest.mark.parametrize("opposite", OPPOSITE_MODES)
def test_winding_does_not_flip_the_normals(opposite):
    ccw = orient(thick_arc(), 1.0)
    cw = orient(thick_arc(), -1.0)
    assert ccw.exterior.is_ccw and not cw.exterior.is_ccw
    center = grasp_center(ccw, centroid(ccw), "auto")
    a, b = seed_grasp(ccw, center, opposite), seed_grasp(cw, center, opposite)
    assert np.allclose(a.normals, b.normals)
    assert_outward(cw, b)


def test_outward_normal_on_edges_vertices_and_holes():
    ccw = [(0, 0), (1, 0), (1, 1), (0, 1)]
    cw = ccw[::-1]
    for ring in (ccw, cw, ccw + [ccw[0]], [(0, 0), (0, 0), (1, 0), (1, 1), (1, 1), (0, 1)]):
        assert np.allclose(outward_normal(ring, (0.5, 0.0)), [0, -1])
        assert np.allclose(outward_normal(ring, (1.0, 0.3)), [1, 0])
        assert np.allclose(outward_normal(ring, (1.0, 1.0)), [np.sqrt(0.5), np.sqrt(0.5)])
    # The same square as a hole: out of the material is into the square.
    assert np.allclose(outward_normal(ccw, (0.5, 0.0), hole=True), [0, 1])
    assert np.allclose(outward_normal(cw, (0.0, 0.0), hole=True), [np.sqrt(0.5), np.sqrt(0.5)])
    # A reflex vertex: its bisector points out of the polygon.
    n = outward_normal(L_SHAPE.exterior.coords, (0.02, 0.02))
    assert np.allclose(n, [np.sqrt(0.5), np.sqrt(0.5)])
    with pytest.raises(ValueError):
        outward_normal([(0, 0), (1, 0), (0, 0)], (0.5, 0))


def star(rng, n=40):
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    radii = rng.uniform(0.02, 0.08, n)
    return Polygon(np.c_[radii * np.cos(angles), radii * np.sin(angles)])


@pytest.mark.parametrize("seed", range(25))
def test_random_concave_shapes_never_raise(seed):
    # Star-shaped and holed outlines, centres from both modes: a valid grasp or a Failed.
    rng = np.random.default_rng(seed)
    poly = star(rng)
    if seed % 2:
        poly = poly.difference(Point(rng.uniform(-0.01, 0.01, 2)).buffer(0.012))
    if not poly.is_valid or poly.geom_type != "Polygon":
        poly = max(shapely.get_parts(shapely.make_valid(poly)), key=lambda p: p.area)
    for mode in ("centroid", "auto"):
        center = grasp_center(poly, centroid(poly) + rng.normal(0, 0.01, 2), mode)
        if isinstance(center, Failed):
            assert mode == "centroid"
            continue
        for opposite in OPPOSITE_MODES:
            g = seed_grasp(poly, center, opposite)
            if isinstance(g, Failed):
                assert g.reason
                continue
            assert all(on_boundary(poly, p) for p in g.contacts)
            assert_outward(poly, g)
            if opposite == "ray":
                assert poly.buffer(ON).covers(LineString(g.contacts))
