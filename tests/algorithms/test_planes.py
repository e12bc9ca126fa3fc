"""Plane fitting, plane frames and top surfaces on known models + seeded noise."""

import numpy as np
import pytest

from topgrasp.algorithms import planes
from topgrasp.algorithms.planes import (
    fit_plane,
    from_plane,
    hypotheses_needed,
    plane_frame,
    to_plane,
)
from topgrasp.algorithms.top_surface import find_top_plane


def rotation(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def noisy_plane(rng, n=4000, noise=0.002):
    xy = rng.uniform(-0.5, 0.5, size=(n, 2))
    return np.c_[xy, rng.normal(0, noise, n)]


def test_plane_with_outliers_is_found_and_faces_the_sensor():
    rng = np.random.default_rng(0)
    R, t = rotation(rng), np.array([0.1, -0.2, 1.2])
    pts = np.r_[noisy_plane(rng), rng.uniform(-0.5, 0.5, (1500, 3))] @ R.T + t
    fit = fit_plane(pts, 0.006, 500, seed=1, towards=np.zeros(3))
    true_n = R[:, 2] if R[:, 2] @ (np.zeros(3) - t) > 0 else -R[:, 2]
    assert np.degrees(np.arccos(fit.normal @ true_n)) < 0.5
    assert fit.normal @ np.zeros(3) + fit.offset > 0  # the sensor is on the normal's side
    assert 3900 <= len(fit.inliers) <= 4200


def test_plane_is_deterministic_under_seed():
    rng = np.random.default_rng(3)
    pts = np.r_[noisy_plane(rng), rng.uniform(-0.5, 0.5, (3000, 3))]
    a, b = fit_plane(pts, 0.005, 200, 5), fit_plane(pts, 0.005, 200, 5)
    assert np.array_equal(a.normal, b.normal) and np.array_equal(a.inliers, b.inliers)


def test_hypotheses_needed_is_ransacs_stopping_count():
    assert hypotheses_needed(0.5, 0.999) == pytest.approx(51.7, abs=0.1)
    assert hypotheses_needed(0.2, 0.999) == pytest.approx(860, abs=2)
    assert hypotheses_needed(1.0, 0.999) == 1.0
    assert hypotheses_needed(0.0, 0.999) == float("inf")


@pytest.mark.parametrize("share", [0.8, 0.15])
def test_ransac_stops_early_on_a_dominant_plane_only(share, monkeypatch):
    """A plane of 80% of the points is found from the first chunk of hypotheses; one of 15%
    makes RANSAC score them all, and it is still found."""
    rng = np.random.default_rng(4)
    n_plane = 4000
    n_noise = int(n_plane * (1 - share) / share)
    pts = np.r_[noisy_plane(rng, n_plane, 0.001), rng.uniform(-0.5, 0.5, (n_noise, 3))]
    scored = []
    count = planes._count_within
    monkeypatch.setattr(planes, "_count_within", lambda *a: scored.append(len(a[1])) or count(*a))
    fit = fit_plane(pts, 0.004, 1000, seed=2)
    assert abs(fit.normal[2]) > np.cos(np.radians(1.0))
    assert len(fit.inliers) >= 0.85 * n_plane
    assert sum(scored) == (planes.SCORE_CHUNK if share == 0.8 else 1000)


def test_plane_fails_cleanly_on_too_few_points():
    assert not fit_plane(np.zeros((2, 3)), 0.01, 10, 0)


def test_frame_round_trip_and_axes():
    rng = np.random.default_rng(1)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    frame = plane_frame(n, np.array([1.0, 2.0, 3.0]), np.array([1.0, 0, 0]))
    R = frame[:3, :3]
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1)
    assert np.allclose(R[:, 2], n)
    uv = rng.normal(size=(10, 2))
    assert np.allclose(to_plane(from_plane(uv, frame), frame), uv)
    # an x hint along the normal still gives a proper frame
    f2 = plane_frame(np.array([1.0, 0, 0]), np.zeros(3), np.array([1.0, 0, 0]))
    assert np.allclose(f2[:3, :3].T @ f2[:3, :3], np.eye(3))


def top(pts, up=np.array([0, 0, 1.0]), **kw):
    args = dict(
        threshold=0.001,
        band=0.003,
        search_depth=None,
        max_tilt_deg=30,
        iterations=200,
        seed=0,
        min_points=20,
    )
    return find_top_plane(pts, up, 0.0, **{**args, **kw})


def test_top_plane_of_a_box_seen_obliquely_is_its_lid():
    # A box whose side face holds more points than its top: the tilt limit keeps the lid.
    rng = np.random.default_rng(4)
    lid = np.c_[rng.uniform(0, 0.1, (400, 2)), np.full(400, 0.1)]
    side = np.c_[rng.uniform(0, 0.1, 1500), np.zeros(1500), rng.uniform(0, 0.1, 1500)]
    pts = np.r_[lid, side] + rng.normal(0, 0.0003, (1900, 3))
    for depth in (None, 0.02):
        fit = top(pts, search_depth=depth)
        assert np.degrees(np.arccos(fit.normal[2])) < 2
        band = pts[fit.inliers]
        assert band[:, 2].min() > 0.1 - 0.004 and len(band) >= 400


@pytest.mark.parametrize("flip", [False, True])
def test_band_does_not_depend_on_normal_sign(flip):
    rng = np.random.default_rng(5)
    levels = rng.choice([0.05, 0.048, 0.04], 600, p=[0.6, 0.2, 0.2])
    pts = np.c_[rng.uniform(0, 0.1, (600, 2)), levels]
    mirror = np.diag([1.0, 1, -1]) if flip else np.eye(3)
    fit = top(pts @ mirror, mirror @ np.array([0, 0, 1.0]), iterations=100)
    assert np.unique(pts[fit.inliers, 2]).tolist() == [0.048, 0.05]


def test_tilted_top_is_refused():
    rng = np.random.default_rng(6)
    xy = rng.uniform(0, 0.1, (500, 2))
    fit = top(np.c_[xy, 0.1 + xy[:, 0]])  # a 45 degree slope
    assert not fit and "within 30 deg of the axis" in fit.reason


def test_slightly_tilted_rim_is_one_plane():
    # A mug rim seen by a RealSense: a ring whose far side reads 6 mm higher than its near side.
    rng = np.random.default_rng(7)
    angle = rng.uniform(0, 2 * np.pi, 400)
    x, y = 0.04 * np.cos(angle), 0.04 * np.sin(angle)
    rim = np.c_[x, y, 0.1 + 0.075 * y + rng.normal(0, 0.0004, 400)]
    wall = np.c_[np.full(900, 0.04), rng.uniform(-0.03, 0.03, 900), rng.uniform(0, 0.1, 900)]
    fit = top(np.r_[rim, wall], search_depth=0.02, threshold=0.002)
    assert set(range(400)) <= set(fit.inliers.tolist())
