"""Grasp candidates on outlines with known answers: boxes, disks, rims, bananas, L-shapes."""

import numpy as np
import pytest
import shapely
from scipy.spatial import cKDTree
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box
from shapely.geometry.polygon import orient

from topgrasp.algorithms.candidates import CANDIDATE_KINDS, Candidates, candidates
from topgrasp.algorithms.hull import outline
from topgrasp.algorithms.rings import SMOOTHING, outline_normals
from topgrasp.model import Failed

ON = 1e-9  # metres: a contact this close to the boundary is on it
ANTIPODAL, PRINCIPAL_AXIS, RIM = (
    CANDIDATE_KINDS.index(k) for k in ("antipodal", "principal_axis", "rim")
)


def angle_deg(a, b):
    """Angles between rows of a and b (unit vectors), degrees."""
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def closing(c: Candidates):
    d = c.contacts[:, 1] - c.contacts[:, 0]
    return d / np.linalg.norm(d, axis=1)[:, None]


def midpoints(c: Candidates):
    return c.contacts.mean(axis=1)


def assert_well_formed(poly, c: Candidates, **kw):
    k = len(c)
    assert c.contacts.shape == c.normals.shape == (k, 2, 2)
    assert c.kind.shape == (k,) and np.issubdtype(c.kind.dtype, np.integer)
    assert set(c.kind.tolist()) <= set(range(len(CANDIDATE_KINDS)))
    assert np.allclose(np.linalg.norm(c.normals, axis=2), 1.0)
    widths = c.widths
    assert np.all(widths >= kw.get("min_width", 0.0))
    assert np.all(widths <= kw.get("max_width", 0.085))
    dist = shapely.distance(poly.boundary, shapely.points(c.contacts.reshape(-1, 2)))
    assert dist.max() < ON  # every contact on the outline
    # Each normal faces the finger that reaches it: contact 0's against the closing
    # direction, contact 1's along it, within the default 75 deg.
    u = closing(c)
    limit = np.cos(np.radians(kw.get("max_angle_deg", 75.0))) - 1e-9
    assert np.all(-np.sum(c.normals[:, 0] * u, axis=1) >= limit)
    assert np.all(np.sum(c.normals[:, 1] * u, axis=1) >= limit)
    # Deduplicated: no two candidates share their contacts, in either order.
    flat = c.contacts.reshape(k, 4)
    both = np.concatenate([flat, c.contacts[:, ::-1].reshape(k, 4)])
    assert len(cKDTree(both).query_pairs(1e-6)) == 0


def assert_outward(poly, c: Candidates, step=1e-4):
    """A small step along each normal leaves the material, one against it enters."""
    p = c.contacts.reshape(-1, 2)
    n = c.normals.reshape(-1, 2)
    out, into = p + step * n, p - step * n
    assert not shapely.contains_xy(poly, out[:, 0], out[:, 1]).any()
    assert shapely.contains_xy(poly, into[:, 0], into[:, 1]).all()


def noisy_box_points(short, long, yaw_deg, centre, noise, seed, spacing=0.0025):
    """A depth-camera-like top surface: a point grid over the box, jittered, turned by yaw."""
    rng = np.random.default_rng(seed)
    xs = np.arange(-long / 2, long / 2 + 1e-12, spacing)
    ys = np.arange(-short / 2, short / 2 + 1e-12, spacing)
    x, y = np.meshgrid(xs, ys)
    pts = np.c_[x.ravel(), y.ravel()] + rng.normal(0.0, noise, (x.size, 2))
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    rot = np.array([[c, -s], [s, c]])
    return pts @ rot.T + centre, rot[:, 0], rot[:, 1]  # points, long axis, short axis


def thick_arc(r_in=0.08, r_out=0.11, start=20.0, stop=160.0, n=120):
    """A banana-like thick circular arc; its centroid lies outside it."""
    t = np.radians(np.linspace(start, stop, n))
    outer = np.c_[r_out * np.cos(t), r_out * np.sin(t)]
    inner = np.c_[r_in * np.cos(t[::-1]), r_in * np.sin(t[::-1])]
    return Polygon(np.r_[outer, inner])


def jagged_circle(r, n, noise, seed, centre=(0.0, 0.0)):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    rr = r + rng.uniform(-noise, noise, n)
    return Polygon(np.c_[centre[0] + rr * np.cos(t), centre[1] + rr * np.sin(t)])


L_SHAPE = shapely.union(box(0, 0, 0.1, 0.02), box(0, 0, 0.02, 0.1))


# --- a box top from a noisy point cloud -------------------------------------------------


@pytest.mark.parametrize("yaw", [23.0, 67.0, 141.0])
def test_noisy_box_is_grasped_across_its_narrow_side(yaw):
    centre = np.array([0.31, -0.12])
    pts, long_axis, short_axis = noisy_box_points(0.06, 0.1, yaw, centre, noise=6e-4, seed=3)
    poly = outline(pts, "pcl", radius=0.006)
    assert isinstance(poly, Polygon)
    c = candidates(poly, points2d=pts)
    assert_well_formed(poly, c)
    assert len(c) > 100

    u = closing(c)
    off_short = np.degrees(np.arccos(np.clip(np.abs(u @ short_axis), 0.0, 1.0)))
    along = (midpoints(c) - centre) @ long_axis
    # Cuts across the narrow side, through the middle half of the long sides.
    across = (off_short < 3.0) & (np.abs(along) < 0.025)
    assert across.sum() >= 10
    sign = np.sign(u[across] @ short_axis)[:, None]
    err0 = angle_deg(c.normals[across, 0], -sign * short_axis)  # outward: against closing
    err1 = angle_deg(c.normals[across, 1], sign * short_axis)
    widths = c.widths[across]
    # Every single cut follows the outline's millimetre bumps, so its width and normals
    # scatter; the typical one is right, and none is far off. (The hull runs along the
    # outermost jittered points, so the outline itself is up to ~1.5 mm wider than the box.)
    assert np.median(np.abs(widths - 0.06)) < 1.5e-3
    assert np.all(np.abs(widths - 0.06) < 3e-3)
    assert np.median(np.r_[err0, err1]) < 2.0
    assert np.mean(np.r_[err0, err1] < 5.0) > 0.9
    # The required one: width within 2 mm, closing within 3 deg, normals within 5 deg.
    good = (np.abs(widths - 0.06) < 2e-3) & (err0 < 5.0) & (err1 < 5.0)
    assert good.any()

    # The principal-axis candidate across the box, through its centre.
    pa = np.flatnonzero(c.kind == PRINCIPAL_AXIS)
    minor = pa[np.argmax(np.abs(u[pa] @ short_axis))]
    assert np.degrees(np.arccos(abs(u[minor] @ short_axis))) < 1.0
    assert np.linalg.norm(midpoints(c)[minor] - centre) < 2e-3
    assert c.widths[minor] == pytest.approx(0.06, abs=2.5e-3)
    s = np.sign(u[minor] @ short_axis)
    assert angle_deg(c.normals[minor, 0], -s * short_axis) < 5.0
    assert angle_deg(c.normals[minor, 1], s * short_axis) < 5.0
    # The long axis (0.1 m) is beyond the default opening: no candidate along it.
    off_long = np.degrees(np.arccos(np.clip(np.abs(u @ long_axis), 0.0, 1.0)))
    assert not np.any((off_long < 3.0) & (np.abs((midpoints(c) - centre) @ short_axis) < 0.01))


def test_noisy_box_normals_are_jagged_unsmoothed():
    # The test above is not easy: raw edge normals of the same outline are far off.
    pts, long_axis, short_axis = noisy_box_points(0.06, 0.1, 23.0, np.zeros(2), noise=6e-4, seed=3)
    poly = outline(pts, "pcl", radius=0.006)
    raw = candidates(poly, smoothing=0.0, max_angle_deg=90.0)
    smooth = candidates(poly, max_angle_deg=90.0)

    def side_errors(c):
        u = closing(c)
        across = (np.degrees(np.arccos(np.clip(np.abs(u @ short_axis), 0, 1))) < 3.0) & (
            np.abs(midpoints(c) @ long_axis) < 0.025
        )
        sign = np.sign(u[across] @ short_axis)[:, None]
        return np.r_[
            angle_deg(c.normals[across, 0], -sign * short_axis),
            angle_deg(c.normals[across, 1], sign * short_axis),
        ]

    raw_err, smooth_err = side_errors(raw), side_errors(smooth)
    assert np.percentile(raw_err, 90) > 10.0
    assert np.percentile(smooth_err, 90) < min(5.0, np.percentile(raw_err, 90) / 3)


def test_principal_axes_from_the_outline_alone():
    rect = shapely.affinity.rotate(
        shapely.segmentize(box(-0.05, -0.02, 0.05, 0.02), 0.002), 30.0, origin=(0, 0)
    )
    rect = shapely.affinity.translate(rect, 0.2, 0.1)
    c = candidates(rect, max_width=0.2)
    pa = c.kind == PRINCIPAL_AXIS
    assert pa.sum() == 2
    minor = np.array([-np.sin(np.radians(30)), np.cos(np.radians(30))])
    widths = np.sort(c.widths[pa])
    assert widths == pytest.approx([0.04, 0.1], abs=1e-9)
    u = closing(c)[pa][np.argmin(c.widths[pa])]
    assert abs(u @ minor) == pytest.approx(1.0, abs=1e-9)
    assert np.allclose(midpoints(c)[pa], [0.2, 0.1], atol=1e-9)  # through the centroid


# --- disks and rims -------------------------------------------------------------------


@pytest.mark.parametrize("r", [0.02, 0.035])
def test_disk_through_the_centre_is_its_diameter(r):
    centre = np.array([0.3, -0.2])
    disk = Point(centre).buffer(r, quad_segs=64)
    c = candidates(disk)
    assert_well_formed(disk, c)
    assert_outward(disk, c)
    through = np.linalg.norm(midpoints(c) - centre, axis=1) < 5e-4
    assert through.sum() >= 36  # one per closing direction at least
    assert np.allclose(c.widths[through], 2 * r, atol=2e-3)
    assert np.all(np.sum(c.normals[through, 0] * c.normals[through, 1], axis=1) < -0.999)
    radial = (c.contacts[through, 0] - centre) / r
    assert np.all(angle_deg(c.normals[through, 0], radial) < 1.0)
    # Closing directions cover [0, pi) evenly.
    angles = np.sort(np.degrees(np.arctan2(closing(c)[through, 1], closing(c)[through, 0])) % 180.0)
    assert np.max(np.diff(np.r_[angles, angles[0] + 180.0])) <= 5.0 + 1e-6


def test_big_disk_gives_nothing():
    # Every chord through the middle is wider than the opening, and the short chords near
    # the edge graze it (normals > 75 deg off the closing line: no friction holds them).
    disk = Point(0.0, 0.0).buffer(0.2, quad_segs=64)
    c = candidates(disk)
    assert isinstance(c, Candidates) and len(c) == 0
    assert c.contacts.shape == c.normals.shape == (0, 2, 2) and c.kind.shape == (0,)
    assert c.widths.shape == (0,)
    grazing = candidates(disk, max_angle_deg=90.0)
    assert len(grazing) > 0 and np.all(grazing.widths <= 0.085)
    assert len(candidates(Point(0, 0).buffer(0.02), min_width=0.05)) == 0


def test_annulus_pinches_the_wall():
    r_out, r_in = 0.098, 0.088
    ring = (
        Point(0, 0).buffer(r_out, quad_segs=64).difference(Point(0, 0).buffer(r_in, quad_segs=64))
    )
    assert len(ring.interiors) == 1
    c = candidates(ring)
    assert_well_formed(ring, c)
    assert_outward(ring, c)
    rim = c.kind == RIM
    assert rim.sum() > 100
    # Radial pinches (the line through the centre): the wall's thickness.
    mid = midpoints(c)
    radial = rim & (np.abs(np.sum(closing(c) * mid, axis=1)) > 0.999 * np.linalg.norm(mid, axis=1))
    assert radial.sum() >= 36
    assert np.allclose(c.widths[radial], 0.01, atol=2e-3)
    for k in np.flatnonzero(radial):
        p = c.contacts[k]
        outer, inner = (0, 1) if np.linalg.norm(p[0]) > np.linalg.norm(p[1]) else (1, 0)
        assert np.linalg.norm(p[outer]) == pytest.approx(r_out, abs=1e-3)
        assert np.linalg.norm(p[inner]) == pytest.approx(r_in, abs=1e-3)
        away = p[outer] / np.linalg.norm(p[outer])
        assert angle_deg(c.normals[k, outer], away) < 2.0  # out of the bowl
        assert angle_deg(c.normals[k, inner], -away) < 2.0  # into the hole
    # Every rim candidate has one contact on the hole.
    on_hole = shapely.distance(ring.interiors[0], shapely.points(c.contacts[rim].reshape(-1, 2)))
    assert np.all(on_hole.reshape(-1, 2).min(axis=1) < ON)
    # The outer pairs across the whole bowl are wider than the opening ...
    through = np.linalg.norm(mid, axis=1) < 1e-3
    assert not np.any(through & (c.kind != PRINCIPAL_AXIS) & (c.kind != RIM))
    assert np.all(c.widths[c.kind == ANTIPODAL] <= 0.085)
    # ... and are there with a wide opening.
    wide = candidates(ring, max_width=0.3)
    outer = (wide.kind == ANTIPODAL) & (np.linalg.norm(midpoints(wide), axis=1) < 1e-3)
    assert outer.sum() >= 36
    assert np.allclose(wide.widths[outer], 2 * r_out, atol=2e-3)


def test_annulus_winding_and_normal_function_agree():
    ring = (
        Point(0, 0).buffer(0.098, quad_segs=32).difference(Point(0, 0).buffer(0.088, quad_segs=32))
    )
    ccw, cw = orient(ring, 1.0), orient(ring, -1.0)
    a, b = candidates(ccw), candidates(cw)
    assert len(a) == len(b) > 0
    order_a = np.lexsort(np.round(a.contacts.reshape(-1, 4), 9).T)
    order_b = np.lexsort(np.round(b.contacts.reshape(-1, 4), 9).T)
    assert np.allclose(a.contacts[order_a], b.contacts[order_b], atol=1e-12)
    assert np.allclose(a.normals[order_a], b.normals[order_b], atol=1e-9)
    for poly, c in ((ccw, a), (cw, b)):
        n = outline_normals(poly, c.contacts.reshape(-1, 2), SMOOTHING)
        assert np.allclose(n.reshape(-1, 2, 2), c.normals, atol=1e-9)


# --- concave outlines -----------------------------------------------------------------


def test_banana_is_grasped_across_its_thickness():
    banana = thick_arc()  # 30 mm thick, radii 80 and 110 mm, 20..160 deg
    c = candidates(banana)
    assert_well_formed(banana, c)
    assert_outward(banana, c)
    mid = midpoints(c)
    r = np.linalg.norm(mid, axis=1)
    u = closing(c)
    radial = np.degrees(np.arccos(np.clip(np.abs(np.sum(u * mid, axis=1)) / r, 0, 1))) < 3.0
    middle = np.abs(np.degrees(np.arctan2(mid[:, 1], mid[:, 0])) - 90.0) < 40.0
    across = radial & middle & (np.abs(r - 0.095) < 5e-3)
    assert across.sum() >= 10
    assert np.allclose(c.widths[across], 0.03, atol=2e-3)
    chords = shapely.linestrings(c.contacts[across])
    assert shapely.covers(banana.buffer(ON), chords).all()  # through material only
    # The report's failure: its grasp on a banana touched it on one side only.
    dist = shapely.distance(banana.boundary, shapely.points(c.contacts[across].reshape(-1, 2)))
    assert dist.max() < ON


def test_u_shape_cut_across_both_arms_gives_each_arm():
    u_shape = thick_arc(r_in=0.05, r_out=0.07, start=-40.0, stop=220.0, n=200)
    c = candidates(u_shape, max_width=0.3)
    assert_well_formed(u_shape, c, max_width=0.3)
    u = closing(c)
    horizontal = np.abs(u[:, 1]) < 1e-9
    # The horizontal line nearest y = 0 crosses the left arm and the right arm.
    y = midpoints(c)[horizontal, 1]
    y0 = y[np.argmin(np.abs(y))]
    assert abs(y0) < 0.002
    level = horizontal & (np.abs(midpoints(c)[:, 1] - y0) < 1e-9)
    arm = np.sqrt(0.07**2 - y0**2) - np.sqrt(0.05**2 - y0**2)
    widths = np.sort(c.widths[level])
    assert widths == pytest.approx([arm, arm, 2 * np.sqrt(0.07**2 - y0**2)], abs=1e-4)
    arms = level & (c.widths < 0.05)
    assert np.all(c.kind[arms] == ANTIPODAL)
    assert shapely.covers(u_shape.buffer(ON), shapely.linestrings(c.contacts[arms])).all()
    # The outermost pair spans the gap between the arms: fingers close on both from outside.
    both = level & (c.widths > 0.1)
    assert not shapely.covers(u_shape, shapely.linestrings(c.contacts[both])).any()


def test_l_shape_arms():
    for poly in (L_SHAPE, shapely.segmentize(L_SHAPE, 0.002)):
        c = candidates(poly)
        assert_well_formed(poly, c)
        assert_outward(poly, c)
        u = closing(c)
        mid = midpoints(c)
        # Across the horizontal arm, vertically, away from the corner: exactly 20 mm with
        # normals straight down and up.
        across = (np.abs(u[:, 0]) < 1e-9) & (mid[:, 0] > 0.04) & (mid[:, 0] < 0.09)
        assert across.sum() >= 10
        assert np.allclose(c.widths[across], 0.02)
        assert np.allclose(c.normals[across, 0], [0, -1])
        assert np.allclose(c.normals[across, 1], [0, 1])
        # Across the vertical arm, horizontally.
        across = (np.abs(u[:, 1]) < 1e-9) & (mid[:, 1] > 0.04) & (mid[:, 1] < 0.09)
        assert across.sum() >= 10
        assert np.allclose(c.widths[across], 0.02)
        # The centroid lies outside the L: the principal axes still find the arms.
        assert not poly.contains(Point(poly.centroid))
        assert np.any(c.kind == PRINCIPAL_AXIS)


def test_contacts_on_vertices_and_edges_along_lines():
    # A square whose sides lie on sweep lines, and lines through its corners: nothing odd.
    square = box(-0.02, -0.02, 0.02, 0.02)
    c = candidates(square, spacing=0.005)
    assert_well_formed(square, c)
    assert_outward(square, c)
    axis = (np.abs(closing(c)[:, 1]) < 1e-12) | (np.abs(closing(c)[:, 0]) < 1e-12)
    assert np.allclose(c.widths[axis], 0.04)


# --- smoothing ------------------------------------------------------------------------


def test_smoothing_steadies_normals_on_a_jagged_circle():
    centre = np.array([0.1, 0.2])
    poly = jagged_circle(0.05, 200, noise=1e-3, seed=5, centre=centre)  # 1.6 mm edges, +-1 mm
    assert poly.is_valid
    ring = np.asarray(poly.exterior.coords)
    probe = 0.5 * (ring[:-1] + ring[1:])  # edge midpoints: the raw normal is the edge's
    radial = (probe - centre) / np.linalg.norm(probe - centre, axis=1)[:, None]
    raw = angle_deg(outline_normals(poly, probe, 0.0), radial)
    smooth = angle_deg(outline_normals(poly, probe, SMOOTHING), radial)
    assert np.median(raw) > 20.0  # the jagged boundary: single edges far off
    assert np.median(smooth) < 3.0
    assert np.percentile(smooth, 95) < 6.0
    assert np.percentile(smooth, 95) < np.percentile(raw, 95) / 6
    # The candidates' normals are the smoothed ones.
    c = candidates(poly)
    n = outline_normals(poly, c.contacts.reshape(-1, 2), SMOOTHING)
    assert np.allclose(n, c.normals.reshape(-1, 2), atol=1e-9)
    radial = (c.contacts - centre) / np.linalg.norm(c.contacts - centre, axis=2)[..., None]
    assert np.percentile(angle_deg(c.normals, radial), 95) < 6.0


def test_smoothed_normal_is_the_chord_normal():
    # On a square's side, a stretch reaching around a corner tilts by the corner's share.
    square = box(0.0, 0.0, 0.1, 0.1)
    n = outline_normals(square, [[0.05, 0.0], [0.095, 0.0], [0.1, 0.0]], 0.01)
    assert np.allclose(n[0], [0, -1])
    # The stretch runs 15 mm along the bottom and 5 mm up the right side.
    expect = np.array([0.005, -0.015]) / np.hypot(0.005, 0.015)
    assert np.allclose(n[1], expect)
    assert np.allclose(n[2], [np.sqrt(0.5), -np.sqrt(0.5)])
    # A hole's normals point into it; a small hole's stretch is capped, not wrapped.
    holed = Polygon(box(0, 0, 0.1, 0.1).exterior, [Point(0.05, 0.05).buffer(0.004).exterior])
    p = np.array([[0.054, 0.05], [0.05, 0.046]])
    assert np.allclose(outline_normals(holed, p, 0.05), [[-1, 0], [0, 1]], atol=1e-3)
    assert np.allclose(outline_normals(holed, p, 0.0), [[-1, 0], [0, 1]], atol=0.06)


# --- what must never raise ------------------------------------------------------------


@pytest.mark.parametrize(
    "bad",
    [
        Polygon(),
        Polygon([(0, 0), (1, 1), (1, 0), (0, 1)]),  # a bow-tie: invalid
        Polygon([(0, 0), (1, 0), (2, 0)]),  # no area
        MultiPolygon([box(0, 0, 0.02, 0.02), box(0.1, 0, 0.12, 0.02)]),
        LineString([(0, 0), (1, 0)]),
        None,
        Failed("no outline"),
        Polygon(
            box(0, 0, 0.02, 0.02).exterior, [box(0.05, 0, 0.06, 0.01).exterior]
        ),  # hole outside
    ],
)
def test_unusable_outlines_give_empty_candidates(bad):
    c = candidates(bad)
    assert isinstance(c, Candidates) and len(c) == 0
    assert c.contacts.shape == (0, 2, 2) and c.normals.shape == (0, 2, 2)
    assert c.kind.shape == (0,)


@pytest.mark.parametrize("seed", range(20))
def test_random_concave_and_holed_shapes(seed):
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, 40))
    radii = rng.uniform(0.02, 0.06, 40)
    poly = Polygon(np.c_[radii * np.cos(angles), radii * np.sin(angles)])
    if seed % 2:
        poly = poly.difference(Point(rng.uniform(-0.005, 0.005, 2)).buffer(0.012))
    if not poly.is_valid or poly.geom_type != "Polygon":
        poly = max(shapely.get_parts(shapely.make_valid(poly)), key=lambda p: p.area)
    c = candidates(poly, points2d=rng.normal(0, 0.02, (50, 2)), smoothing=0.002)
    assert_well_formed(poly, c)
    # Pieces (not outermost pairs) run through material; with a hole, rim pieces exist.
    rim = c.kind == RIM
    if len(poly.interiors):
        assert rim.any()
    assert shapely.covers(poly.buffer(ON), shapely.linestrings(c.contacts[rim])).all()


def test_parameters_and_widths():
    disk = Point(0, 0).buffer(0.03, quad_segs=32)
    few = candidates(disk, directions=4, min_width=0.055)
    assert len(few) > 0 and np.all(few.widths >= 0.055)
    angles = np.degrees(np.arctan2(closing(few)[:, 1], closing(few)[:, 0])) % 180.0
    # Four directions, plus the principal axes (a disk's are arbitrary).
    assert len(np.unique(np.round(angles[few.kind == ANTIPODAL], 6))) <= 4
    with pytest.raises(ValueError):
        candidates(disk, directions=0)
    with pytest.raises(ValueError):
        candidates(disk, spacing=0.0)
    with pytest.raises(ValueError):
        candidates(disk, smoothing=-1.0)
    with pytest.raises(ValueError):
        candidates(disk, max_angle_deg=120.0)
    with pytest.raises(ValueError):
        candidates(disk, points2d=np.zeros((5, 3)))
    with pytest.raises(ValueError):
        outline_normals(Polygon(), [[0, 0]], 0.01)
    assert outline_normals(disk, np.empty((0, 2)), 0.01).shape == (0, 2)
