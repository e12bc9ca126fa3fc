"""The sign-free model: y y^T regressed in a frame the geometry orients, on seeded data."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from topgrasp.learn import models
from topgrasp.learn.crossval import cross_validate
from topgrasp.learn.features import orient, planar_features
from topgrasp.learn.models import angle_error_deg, geometry_weights
from topgrasp.learn.signfree import (
    descriptors,
    edge_frame,
    outer_targets,
    principal_direction,
    sign_free_features,
    smat,
    svec,
)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _random_signs(rng, shape):
    return np.where(rng.random(shape) < 0.5, -1.0, 1.0)


def test_svec_is_an_isometry_and_smat_its_inverse():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(20, 3, 3))
    A = A + A.transpose(0, 2, 1)
    B = rng.normal(size=(20, 3, 3))
    B = B + B.transpose(0, 2, 1)
    np.testing.assert_allclose(smat(svec(A)), A, atol=1e-12)
    np.testing.assert_allclose(
        np.linalg.norm(svec(A) - svec(B), axis=1), np.linalg.norm(A - B, axis=(1, 2)), rtol=1e-12
    )


def test_outer_targets_have_no_sign_and_give_back_the_direction():
    rng = np.random.default_rng(1)
    y = rng.normal(size=(50, 3))
    T = outer_targets(y)
    np.testing.assert_array_equal(outer_targets(-y), T)
    np.testing.assert_allclose(outer_targets(3.0 * y), T, atol=1e-12)  # lengths do not count
    np.testing.assert_array_less(angle_error_deg(principal_direction(T), y), 1e-6)
    # a scaled or noisy prediction keeps its principal direction
    np.testing.assert_array_less(angle_error_deg(principal_direction(0.2 * T), y), 1e-6)
    got = principal_direction(np.vstack([T[:1], np.full((1, 6), np.nan)]))
    assert np.isfinite(got[0]).all() and np.isnan(got[1]).all()


def _geometry(m, seed):
    """Random principal components with random signs, and a sensor and base around them."""
    rng = np.random.default_rng(seed)
    vectors = Rotation.random(m, random_state=seed).as_matrix() * _random_signs(rng, (m, 1, 3))
    to_sensor = rng.normal(size=(m, 3)) * rng.uniform(0.5, 1.0, (m, 1))
    reach = np.where(rng.random(m) < 0.5, rng.uniform(0.2, 0.3, m), rng.uniform(0.4, 0.6, m))
    positions = reach[:, None] * _unit(rng.normal(size=(m, 3)))  # grasp point - base
    values = np.sort(rng.uniform(0.1, 1.0, (m, 3)), axis=1)[:, ::-1]
    return rng, vectors, to_sensor, positions, values


def test_edge_frame_takes_its_signs_from_the_geometry_not_from_pca():
    rng, vectors, to_sensor, positions, _ = _geometry(100, 2)
    F = edge_frame(vectors, to_sensor, -positions)
    np.testing.assert_allclose(
        np.einsum("gia,gib->gab", F, F), np.broadcast_to(np.eye(3), (100, 3, 3)), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(F), 1.0, atol=1e-12)  # right-handed
    np.testing.assert_allclose(
        np.abs(np.einsum("gi,gi->g", F[:, :, 0], vectors[:, :, 0])), 1.0, atol=1e-12
    )  # t is the first component
    assert (np.einsum("gi,gi->g", F[:, :, 1], to_sensor) > 0).all()  # e2 faces the sensor
    assert (np.einsum("gi,gi->g", F[:, :, 2], -positions) >= 0).all()  # e3: the base's side
    flipped = vectors * _random_signs(rng, (100, 1, 3))
    np.testing.assert_allclose(edge_frame(flipped, to_sensor, -positions), F, atol=1e-12)
    # a sensor on the edge's line: e2 falls back to the second component
    along = edge_frame(vectors[:1], 2.0 * vectors[:1, :, 0], -positions[:1])
    np.testing.assert_allclose(np.abs(along[0, :, 1] @ vectors[0, :, 1]), 1.0, atol=1e-12)


def test_sign_free_features_write_a_local_matrix_in_world_coordinates():
    _, vectors, to_sensor, positions, _ = _geometry(30, 3)
    F = edge_frame(vectors, to_sensor, -positions)
    X = sign_free_features(F)
    assert X.shape == (30, 6, 6)
    np.testing.assert_allclose(
        np.einsum("gki,gkj->gij", X, X), np.broadcast_to(np.eye(6), (30, 6, 6)), atol=1e-12
    )
    theta = np.array([0.3, -1.0, 2.0, 0.5, -0.2, 0.7])
    local = smat(theta)
    np.testing.assert_allclose(
        np.einsum("gij,j->gi", X, theta),
        svec(np.einsum("gia,ab,gjb->gij", F, local, F)),
        atol=1e-12,
    )


def _rule_set(m, seed, angle_deg, noise_deg=2.0):
    """Labels a fixed function of the local geometry, with noise and random signs; PCs
    with random signs. Across the first component t, the label is turned by
    angle_deg(distance from the base) degrees from the direction to the sensor towards
    the base's side (computed here from the geometry, not with `edge_frame`)."""
    rng, vectors, to_sensor, positions, values = _geometry(m, seed)
    t = vectors[:, :, 0]

    def across(v, *axes):  # v with its components along the (unit) axes removed, unit
        for axis in axes:
            v = v - np.einsum("gi,gi->g", v, axis)[:, None] * axis
        return _unit(v)

    to_sensor_across = across(to_sensor, t)
    base_side = across(-positions, t, to_sensor_across)
    a = np.radians(angle_deg(np.linalg.norm(positions, axis=1)))[:, None]
    y = np.cos(a) * to_sensor_across + np.sin(a) * base_side
    F = edge_frame(vectors, to_sensor, -positions)
    y = _unit(y + np.radians(noise_deg) * rng.normal(size=y.shape) / np.sqrt(3))
    y *= _random_signs(rng, (m, 1))
    return {
        "vectors": vectors,
        "y": y,
        "positions": positions,
        "X": sign_free_features(F),
        "descriptors": descriptors(values, F, positions),
    }


def test_a_fixed_rule_is_recovered_and_the_papers_regression_cannot_learn_it():
    s = _rule_set(200, 4, lambda reach: np.full_like(reach, 35.0))
    sign_free = cross_validate(s["X"], s["y"], s["positions"], model="lr", sign_free=True)
    assert sign_free["mean_error_deg"] < 3.0  # the noise is 2 degrees
    # the paper's LR on the same geometry: PCA signs are random, the label's too
    paper = cross_validate(planar_features(s["vectors"]), s["y"], s["positions"], model="lr")
    assert paper["mean_error_deg"] > 40.0
    # ... and orienting the components towards the base fixes no sign that matters
    towards = orient(s["vectors"], "sensor", reference=np.zeros(3), points=s["positions"])
    assert cross_validate(towards, s["y"], s["positions"], model="lr")["mean_error_deg"] > 30


def test_a_rule_that_changes_at_the_reach_boundary_needs_the_geometry_weights():
    s = _rule_set(300, 5, lambda reach: np.where(reach < 0.35, 20.0, 75.0))
    lr = cross_validate(s["X"], s["y"], s["positions"], model="lr", sign_free=True)
    lwr = cross_validate(
        s["X"],
        s["y"],
        s["positions"],
        model="lwr",
        weights="geometry",
        sign_free=True,
        descriptors=s["descriptors"],
    )
    assert lr["mean_error_deg"] > 15.0  # one local matrix cannot turn both ways
    assert np.median(lwr["errors_deg"]) < 3.0 and lwr["mean_error_deg"] < 6.0


@pytest.mark.parametrize(
    "model, weights",
    [("lr", "gaussian"), ("lwr", "gaussian"), ("lwr", "boundary"), ("lwr", "geometry")],
)
def test_flipping_labels_changes_no_sign_free_prediction(model, weights):
    s = _rule_set(80, 6, lambda reach: np.full_like(reach, 50.0), noise_deg=10.0)
    flips = _random_signs(np.random.default_rng(7), (80, 1))
    a, b = (
        cross_validate(
            s["X"],
            y,
            s["positions"],
            model=model,
            weights=weights,
            sign_free=True,
            descriptors=s["descriptors"],
        )
        for y in (s["y"], flips * s["y"])
    )
    np.testing.assert_allclose(a["errors_deg"], b["errors_deg"], atol=1e-9)
    # the paper's regression does depend on the stored signs
    X = planar_features(s["vectors"])
    c, d = (
        cross_validate(
            X, y, s["positions"], model=model, weights=weights, descriptors=s["descriptors"]
        )
        for y in (s["y"], flips * s["y"])
    )
    assert np.abs(c["errors_deg"] - d["errors_deg"]).max() > 1.0


def test_geometry_weights_are_gaussian_up_to_a_row_scale_and_never_all_zero():
    rng = np.random.default_rng(8)
    g_train, g_query = rng.normal(size=(40, 6)), rng.normal(size=(5, 6))
    w = geometry_weights(g_train, g_query)
    assert w.shape == (5, 40)
    np.testing.assert_allclose(w.max(axis=1), 1.0)
    plain = np.exp(-0.5 * ((g_query[:, None] - g_train[None]) ** 2).sum(-1))
    np.testing.assert_allclose(w, plain / plain.max(axis=1, keepdims=True), rtol=1e-12)
    far = geometry_weights(g_train, g_query[:1] + 1e3)  # plain Gaussian weights underflow
    assert far.max() == 1.0 and np.count_nonzero(far) >= 1
    with pytest.raises(ValueError, match="descriptors"):
        geometry_weights(g_train, g_query[:, :3])


def test_geometry_weights_need_descriptors():
    s = _rule_set(30, 9, lambda reach: np.full_like(reach, 10.0))
    with pytest.raises(ValueError, match="need descriptors"):
        cross_validate(
            s["X"], s["y"], s["positions"], model="lwr", weights="geometry", sign_free=True
        )
    fit = models.fit(s["X"], outer_targets(s["y"]))
    assert fit.shape == (6,)
