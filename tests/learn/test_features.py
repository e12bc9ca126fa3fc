"""Local-geometry features on known shapes: planes, spheres, ellipsoids, degenerate sets."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from topgrasp.errors import ConfigError
from topgrasp.learn.features import (
    EIGENVALUE_FLOOR,
    ELLIPSOID_GRID,
    N_ELLIPSOID,
    ellipsoid_features,
    local_geometry,
    neighbourhood,
    orient,
    planar_features,
)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _noisy_plane(rng, normal, centre, n=400, half=0.02, noise=2e-4):
    """n points of the plane through centre with the given normal, +-half metres wide."""
    u = _unit(np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0]))
    v = np.cross(normal, u)
    a, b = rng.uniform(-half, half, (2, n))
    return centre + a[:, None] * u + b[:, None] * v + rng.normal(0, noise, n)[:, None] * normal


def test_neighbourhood_is_the_k_nearest_points():
    rng = np.random.default_rng(0)
    cloud = rng.uniform(-1, 1, (500, 3))
    grasps = rng.uniform(-1, 1, (7, 3))
    neigh = neighbourhood(cloud, grasps, 12)
    assert neigh.shape == (7, 12, 3)
    for g, rows in zip(grasps, neigh):
        expected = cloud[np.argsort(np.linalg.norm(cloud - g, axis=1))[:12]]
        np.testing.assert_array_equal(rows, expected)
    assert neighbourhood(cloud, grasps, 1).shape == (7, 1, 3)
    with pytest.raises(ConfigError, match="k must be"):
        neighbourhood(cloud, grasps, 501)


def test_covariance_is_the_unnormalised_sum():
    # Six points +-a e1, +-b e2, +-c e3 about 0: the sum of x x^T is diag(2a^2, 2b^2, 2c^2).
    a, b, c = 0.03, 0.02, 0.01
    pts = np.array([[a, 0, 0], [-a, 0, 0], [0, b, 0], [0, -b, 0], [0, 0, c], [0, 0, -c]])
    rot = Rotation.random(random_state=3).as_matrix()
    values, vectors = local_geometry((pts @ rot.T)[None])
    np.testing.assert_allclose(values[0], 2 * np.array([a, b, c]) ** 2, rtol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(vectors[0] * rot, axis=0)), 1.0, rtol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_third_component_of_a_noisy_plane_is_its_normal(seed):
    rng = np.random.default_rng(seed)
    normal = _unit(rng.normal(size=3))
    centre = rng.uniform(-0.5, 0.5, 3)
    cloud = _noisy_plane(rng, normal, centre)
    values, vectors = local_geometry(neighbourhood(cloud, centre[None], 60))
    assert np.all(np.diff(values, axis=1) <= 0)
    assert abs(vectors[0, :, 2] @ normal) > 0.999  # either sign
    assert np.all(np.abs(vectors[0, :, :2].T @ normal) < 0.05)  # the others lie in the plane
    feats = planar_features(vectors)
    np.testing.assert_array_equal(feats, vectors)
    assert feats is not vectors


def test_features_move_with_the_cloud():
    rng = np.random.default_rng(1)
    cloud = rng.normal(size=(300, 3)) * [0.03, 0.02, 0.005]
    grasps = cloud[:5]
    rot = Rotation.random(random_state=2).as_matrix()
    shift = np.array([0.3, -0.1, 0.7])
    v0, e0 = local_geometry(neighbourhood(cloud, grasps, 40))
    v1, e1 = local_geometry(neighbourhood(cloud @ rot.T + shift, grasps @ rot.T + shift, 40))
    np.testing.assert_allclose(v1, v0, rtol=1e-9)
    rotated = np.einsum("ij,gjk->gik", rot, e0)
    np.testing.assert_allclose(np.abs(np.sum(rotated * e1, axis=1)), 1.0, atol=1e-9)


def test_grid_is_the_papers_26_parameter_points():
    assert N_ELLIPSOID == 26 and ELLIPSOID_GRID.shape == (26, 3)
    np.testing.assert_allclose(np.linalg.norm(ELLIPSOID_GRID, axis=1), 1.0)
    # theta-major: theta = pi/4 (second theta), phi = -pi/4 (first phi) is column 3.
    t, p = np.pi / 4, -np.pi / 4
    np.testing.assert_allclose(
        ELLIPSOID_GRID[3], [np.cos(t) * np.cos(p), np.cos(t) * np.sin(p), np.sin(t)]
    )
    np.testing.assert_array_equal(ELLIPSOID_GRID[24:], [[0, 0, -1], [0, 0, 1]])


def test_isotropic_neighbourhood_has_radial_normals():
    # Points uniformly on a small sphere about the grasp point: the fitted ellipsoid is a
    # sphere, so each normal is parallel to its own parametric point's direction.
    rng = np.random.default_rng(4)
    cloud = 0.01 * _unit(rng.normal(size=(20000, 3)))
    values, vectors = local_geometry(neighbourhood(cloud, np.zeros((1, 3)), len(cloud)))
    assert values[0, 2] / values[0, 0] > 0.97
    normals = ellipsoid_features(values, vectors)[0]
    radial = vectors[0] @ ELLIPSOID_GRID.T  # (3, 26): the parametric directions, world frame
    cos = np.sum(_unit(normals.T) * radial.T, axis=1)
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 1.0  # same sign too


def test_ellipsoid_normals_are_perpendicular_to_the_surface_and_poles_as_written():
    values = np.array([[5e-3, 2e-3, 4e-4]])
    vectors = Rotation.random(random_state=6).as_matrix()[None]
    feats = ellipsoid_features(values, vectors)
    assert feats.shape == (1, 3, 26)

    def surface(t, p):  # the paper's parametric point, world frame
        local = values[0] * [np.cos(t) * np.cos(p), np.cos(t) * np.sin(p), np.sin(t)]
        return vectors[0] @ local

    h = 1e-6
    for j, (t, p) in enumerate(
        (t, p) for t in np.arange(8) * np.pi / 4 for p in (-np.pi / 4, 0.0, np.pi / 4)
    ):
        for dt, dp in ((h, 0.0), (0.0, h)):
            tangent = surface(t + dt, p + dp) - surface(t - dt, p - dp)
            if np.linalg.norm(tangent) > 1e-12:  # d/dphi vanishes at theta = pi/2
                assert abs(_unit(tangent) @ _unit(feats[0, :, j])) < 1e-6
        # and it is the gradient of the implicit equation there, outward
        x = vectors[0].T @ surface(t, p)
        np.testing.assert_allclose(
            vectors[0].T @ feats[0, :, j], 2 * x / values[0] ** 2, rtol=1e-10, atol=1e-9
        )
    # the poles, the paper's convention as written: [0 0 -+l1] in the eigenbasis
    np.testing.assert_allclose(feats[0, :, 24], -values[0, 0] * vectors[0, :, 2])
    np.testing.assert_allclose(feats[0, :, 25], values[0, 0] * vectors[0, :, 2])


def test_flat_neighbourhood_is_finite_and_points_along_the_normal():
    # A perfectly planar neighbourhood: l3 = 0 exactly.
    rng = np.random.default_rng(7)
    pts = np.column_stack([rng.uniform(-0.02, 0.02, (50, 2)), np.zeros(50)])
    values, vectors = local_geometry(pts[None])
    assert values[0, 2] == 0.0
    feats = ellipsoid_features(values, vectors)
    assert np.all(np.isfinite(feats))
    off_plane = np.abs(ELLIPSOID_GRID[:24, 2]) > 0.5  # sin(theta) != 0
    dirs = _unit(feats[0].T[:24][off_plane])
    assert np.all(np.abs(dirs[:, 2]) > 1 - 1e-6)
    lengths = np.linalg.norm(feats[0], axis=0)
    assert lengths.max() / lengths[:24].min() <= 1.01 / EIGENVALUE_FLOOR
    # all points coincident: no shape at all, still finite
    assert np.all(np.isfinite(ellipsoid_features(*local_geometry(np.zeros((1, 5, 3))))))


def test_unit_normals():
    values = np.array([[5e-3, 2e-3, 4e-4]])
    vectors = Rotation.random(random_state=8).as_matrix()[None]
    unit = ellipsoid_features(values, vectors, unit=True)
    raw = ellipsoid_features(values, vectors)
    np.testing.assert_allclose(np.linalg.norm(unit, axis=1), 1.0)
    np.testing.assert_allclose(unit, _unit(raw.transpose(0, 2, 1)).transpose(0, 2, 1))


@pytest.mark.parametrize("axis", range(3))
def test_flipping_an_eigenvector_permutes_the_ellipsoid_normals(axis):
    values = np.array([[5e-3, 2e-3, 4e-4]])
    vectors = Rotation.random(random_state=9).as_matrix()[None]
    flipped = vectors.copy()
    flipped[:, :, axis] *= -1
    a = ellipsoid_features(values, vectors)[0].T
    b = ellipsoid_features(values, flipped)[0].T
    match = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2) < 1e-9 * np.abs(a).max()
    assert np.all(match.any(axis=1)) and np.all(match.any(axis=0))  # same set of vectors


def _random_frames(g, seed):
    return Rotation.random(g, random_state=seed).as_matrix()


def test_oracle_orientation_puts_every_column_within_90_deg_of_its_label():
    rng = np.random.default_rng(10)
    feats = _random_frames(200, 11)
    labels = _unit(rng.normal(size=(200, 3)))
    out = orient(feats, "oracle", labels=labels)
    assert np.all(np.einsum("gin,gi->gn", out, labels) >= 0)
    np.testing.assert_array_equal(np.abs(out), np.abs(feats))
    np.testing.assert_array_equal(orient(feats, "none"), feats)


def test_label_free_orientations():
    rng = np.random.default_rng(12)
    feats = _random_frames(100, 13)
    points = rng.uniform(-0.6, 0.6, (100, 3))
    sensor = np.array([0.0, 0.0, 1.0])
    out = orient(feats, "sensor", reference=sensor, points=points)
    assert np.all(np.einsum("gin,gi->gn", out, sensor - points) >= 0)
    up = _unit(np.array([0.1, -0.2, 1.0]))
    out = orient(feats, "up", reference=up)
    assert np.all(np.einsum("gin,i->gn", out, up) >= 0)
    np.testing.assert_array_equal(np.abs(out), np.abs(feats))


def test_orient_rejects_bad_requests():
    feats = _random_frames(3, 14)
    with pytest.raises(ConfigError, match="how must be one of"):
        orient(feats, "label")
    with pytest.raises(ValueError, match="needs labels"):
        orient(feats, "oracle")
    with pytest.raises(ValueError, match="needs points"):
        orient(feats, "sensor", reference=np.zeros(3))
    with pytest.raises(ValueError, match="needs reference"):
        orient(feats, "up")
