"""Top-surface outlines on point grids of known shapes, with seeded depth-camera-like noise."""

import numpy as np
import pytest
import shapely
from scipy.spatial import Delaunay
from shapely.geometry import Point, Polygon

from topgrasp.algorithms.hull import BACKENDS, outline
from topgrasp.model import Failed

SPACING = 0.002  # a depth camera at ~1 m: 1.5-2 mm between points
NOISE = 0.0003


def grid(inside, lo, hi, seed=0, spacing=SPACING, noise=NOISE):
    """Grid points of [lo, hi]^2 where inside(points) holds, jittered by Gaussian noise."""
    xs = np.arange(lo, hi + 1e-12, spacing)
    x, y = np.meshgrid(xs, xs)
    pts = np.c_[x.ravel(), y.ravel()]
    pts = pts[inside(pts)]
    return pts + np.random.default_rng(seed).normal(0.0, noise, pts.shape)


def radius(p):
    return np.hypot(p[:, 0], p[:, 1])


def square(seed=0):
    return grid(lambda p: np.ones(len(p), bool), 0.0, 0.1, seed)


def disk(seed=0, r=0.05):
    return grid(lambda p: radius(p) <= r, -r - 0.01, r + 0.01, seed)


def annulus(seed=0, r_in=0.06, r_out=0.09):
    return grid(lambda p: (radius(p) >= r_in) & (radius(p) <= r_out), -0.1, 0.1, seed)


def l_shape(seed=0):
    return grid(
        lambda p: ((p[:, 0] <= 0.1) & (p[:, 1] <= 0.02)) | ((p[:, 0] <= 0.02) & (p[:, 1] <= 0.1)),
        0.0,
        0.1,
        seed,
    )


# Parameters that follow concavities and holes; the defaults (the report's radius and alpha, the
# module's ratio) suit the convex square and disk.
CONCAVE = {"pcl": {"radius": 0.01}, "concave": {}}


@pytest.mark.parametrize("backend", BACKENDS)
def test_square_area(backend):
    shape = outline(square(), backend)
    assert isinstance(shape, Polygon) and shape.is_valid
    assert shape.area == pytest.approx(0.01, rel=0.03)
    assert shape.exterior.is_ccw


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("seed", [0, 1])
def test_disk_area(backend, seed):
    r = 0.05
    shape = outline(disk(seed, r), backend)
    assert shape.is_valid and not shape.interiors
    # Grid points stop up to half a spacing inside the circle; the hull cannot be larger.
    assert shape.area == pytest.approx(np.pi * r**2, rel=0.05)


@pytest.mark.parametrize("backend", ["pcl", "concave"])
def test_small_concave_alpha_matches_square_and_disk(backend):
    kw = {"radius": 0.006} if backend == "pcl" else {}
    assert outline(square(3), backend, **kw).area == pytest.approx(0.01, rel=0.03)
    assert outline(disk(3), backend, **kw).area == pytest.approx(np.pi * 0.05**2, rel=0.05)


@pytest.mark.parametrize("backend", ["pcl", "concave"])
def test_annulus_keeps_its_hole(backend):
    shape = outline(annulus(), backend, **CONCAVE[backend])
    assert shape.is_valid
    assert len(shape.interiors) == 1
    hole = Polygon(shape.interiors[0])
    assert hole.area == pytest.approx(np.pi * 0.06**2, rel=0.06)
    assert not shape.covers(Point(0, 0))
    assert shape.area == pytest.approx(np.pi * (0.09**2 - 0.06**2), rel=0.06)


def test_thin_bowl_rim_keeps_its_hole_with_a_small_pcl_radius():
    # A 1 cm rim of 9.8 cm outer radius, like the report's bowl, at the stage default radius.
    rim = annulus(4, 0.088, 0.098)
    shape = outline(rim, "pcl", radius=0.006)
    assert len(shape.interiors) == 1
    # Up to half a spacing is lost on each side of a 1 cm band: about 15% of its area.
    assert shape.area == pytest.approx(np.pi * (0.098**2 - 0.088**2), rel=0.15)
    # The report's radius (PCL's alpha) of 0.1 m exceeds the hollow's: the bowl becomes a disk.
    assert not outline(rim, "pcl", radius=0.1).interiors


@pytest.mark.parametrize(
    "backend,kw",
    [("convex", {}), ("alphashape", {"alpha": 0.01}), ("alphashape", {"alpha": 200.0})],
)
def test_convex_and_alphashape_fill_the_annulus(backend, kw):
    # alphashape fills holes whatever its alpha: it unions every face polygonize finds.
    shape = outline(annulus(), backend, **kw)
    assert shape.is_valid and not shape.interiors
    assert shape.covers(Point(0, 0))
    assert shape.area == pytest.approx(np.pi * 0.09**2, rel=0.05)


@pytest.mark.parametrize("backend", ["pcl", "concave"])
def test_l_shape_stays_concave(backend):
    pts = l_shape()
    shape = outline(pts, backend, **CONCAVE[backend])
    convex = outline(pts, "convex")
    assert shape.is_valid
    assert shape.area == pytest.approx(0.0036, rel=0.15)
    assert shape.area < 0.65 * convex.area
    assert not shape.covers(Point(0.06, 0.06))  # the notch
    assert convex.covers(Point(0.06, 0.06))


@pytest.mark.parametrize("backend", BACKENDS)
def test_degenerate_inputs_fail(backend):
    line = np.c_[np.linspace(0, 0.1, 50), np.linspace(0, 0.05, 50)]
    cases = {
        "no points": np.zeros((0, 2)),
        "two points": np.array([[0.0, 0.0], [0.1, 0.0]]),
        "collinear": line,
        "coincident": np.zeros((10, 2)),
        "nan": np.r_[square()[:100], [[np.nan, 0.0]]],
    }
    for name, pts in cases.items():
        result = outline(pts, backend)
        assert isinstance(result, Failed) and not result, name
        assert result.reason
    assert "3" in outline(cases["two points"], backend).reason
    assert "collinear" in outline(line, backend).reason


def test_three_points_make_a_triangle():
    tri = np.array([[0.0, 0.0], [0.01, 0.0], [0.0, 0.01]])
    for backend in BACKENDS:
        shape = outline(tri, backend, **({"radius": 1.0} if backend == "pcl" else {}))
        assert shape.area == pytest.approx(5e-5), backend


def test_bad_arguments_raise():
    with pytest.raises(ValueError):
        outline(square(), "nope")
    with pytest.raises(ValueError):
        outline(square(), "pcl", radius=0.0)
    with pytest.raises(ValueError):
        outline(square(), "concave", ratio=1.5)
    with pytest.raises(ValueError):
        outline(np.zeros((5, 3)), "convex")


def test_pcl_radius_too_small_fails():
    result = outline(square(), "pcl", radius=1e-4)
    assert isinstance(result, Failed) and "radius" in result.reason


def test_several_pieces_keep_the_largest():
    # (shapely's concave_hull always returns one connected polygon, so only pcl splits.)
    big = disk(0, 0.04)
    small = disk(1, 0.015) + [0.1, 0.0]
    shape = outline(np.r_[big, small], "pcl", radius=0.006)
    assert isinstance(shape, Polygon)
    assert shape.area == pytest.approx(np.pi * 0.04**2, rel=0.06)
    assert not shape.covers(Point(0.1, 0.0))


def kept_triangles_union(pts, radius):
    """Reference for the pcl backend: the plain union of the kept Delaunay triangles."""
    tri = Delaunay(pts)
    corners = pts[tri.simplices]
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    ab, ac = b - a, c - a
    area2 = np.abs(ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0])
    r = (
        np.linalg.norm(b - c, axis=1)
        * np.linalg.norm(c - a, axis=1)
        * np.linalg.norm(a - b, axis=1)
        / (2 * area2)
    )
    return shapely.union_all(shapely.polygons(corners[r <= radius]))


@pytest.mark.parametrize("seed", range(12))
def test_pcl_equals_the_union_of_kept_triangles(seed):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 0.1, (rng.integers(30, 300), 2))
    radius = rng.uniform(0.004, 0.03)
    shape = outline(pts, "pcl", radius=radius)
    ref = kept_triangles_union(pts, radius)
    if isinstance(shape, Failed):
        assert ref.is_empty
        return
    largest = max(shapely.get_parts(ref), key=lambda p: p.area)
    assert shape.is_valid
    assert shape.symmetric_difference(largest).area < 1e-12


@pytest.mark.parametrize("seed", range(6))
def test_results_are_always_valid_polygons(seed):
    # Noisy shapes with flying pixels around them: every backend gives one valid Polygon.
    rng = np.random.default_rng(100 + seed)
    base = [square, disk, annulus, l_shape][seed % 4](seed)
    outliers = rng.uniform(base.min(0) - 0.02, base.max(0) + 0.02, (20, 2))
    pts = np.r_[base, outliers]
    for backend, kw in [
        ("pcl", {"radius": 0.006}),
        ("pcl", {}),
        ("concave", {}),
        ("concave", {"ratio": 0.05}),
        ("convex", {}),
    ]:
        shape = outline(pts, backend, **kw)
        assert isinstance(shape, Polygon), (backend, kw, shape)
        assert shape.is_valid and not shape.is_empty and shape.exterior.is_ccw


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")  # the library's numpy.bmat
def test_alphashape_matches_the_library_on_a_small_cloud():
    import alphashape

    pts = disk(5, 0.02)
    ours = outline(pts, "alphashape", alpha=300.0)
    theirs = alphashape.alphashape(pts, 300.0)
    assert ours.symmetric_difference(theirs).area < 1e-12
