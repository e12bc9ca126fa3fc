"""Regression onto the closing direction: known answers on seeded synthetic data."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from topgrasp.errors import ConfigError
from topgrasp.learn import models
from topgrasp.learn.features import ellipsoid_features, orient
from topgrasp.learn.models import (
    PAPER_ALPHA,
    angle_error_deg,
    boundary_weights,
    fit,
    fit_gradient_descent,
    fit_linear,
    fit_weighted,
    gaussian_weights,
    lwr_predict,
    predict,
)
from topgrasp.model import Failed


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _linear_data(m=60, n=4, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(m, 3, n))
    theta = rng.normal(size=n)
    return X, theta, np.einsum("mij,j->mi", X, theta)


def _ellipsoid_data(m, seed, unit=False):
    """Ellipsoid features of random neighbourhoods (metre-scale eigenvalues), oracle-oriented
    towards labels that depend on position; points in the arm's workspace."""
    rng = np.random.default_rng(seed)
    frames = Rotation.random(m, random_state=seed).as_matrix()
    values = np.sort(rng.uniform(1e-5, 1e-3, (m, 3)), axis=1)[:, ::-1]
    points = rng.uniform(-0.6, 0.6, (m, 3))
    y = _unit(frames[:, :, 2] + 0.3 * points)
    X = ellipsoid_features(values, orient(frames, "oracle", labels=y), unit=unit)
    return X, y, points


def test_sign_free_angle():
    rng = np.random.default_rng(1)
    y = _unit(rng.normal(size=(50, 3)))
    np.testing.assert_array_equal(angle_error_deg(y, y), 0.0)
    np.testing.assert_array_equal(angle_error_deg(-y, y), 0.0)
    np.testing.assert_allclose(angle_error_deg(-3.0 * y, y), 0.0, atol=1e-12)
    a = np.array([[1.0, 0, 0], [1.0, 1.0, 0], [-1.0, 1.0, 0], [0, 0, 0]])
    b = np.array([[0, 1.0, 0], [1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]])
    np.testing.assert_allclose(angle_error_deg(a, b)[:3], [90.0, 45.0, 45.0])
    assert np.isnan(angle_error_deg(a, b)[3])  # no predicted direction
    errors = angle_error_deg(_unit(rng.normal(size=(1000, 3))), y[:1].repeat(1000, 0))
    assert errors.min() >= 0 and errors.max() <= 90


@pytest.mark.parametrize("n", [3, 5, 26])
def test_closed_form_recovers_theta_on_noiseless_linear_data(n):
    X, theta, y = _linear_data(m=80, n=n, seed=n)
    np.testing.assert_allclose(fit_linear(X, y), theta, rtol=1e-10, atol=1e-12)


def test_fits_work_for_any_number_of_rows():
    """The sign-free model regresses 6-vectors (the entries of y y^T) with the same fits."""
    rng = np.random.default_rng(21)
    X = rng.normal(size=(70, 6, 4))
    theta = rng.normal(size=4)
    y = np.einsum("mij,j->mi", X, theta)
    np.testing.assert_allclose(fit(X, y), theta, rtol=1e-10, atol=1e-12)
    p = rng.uniform(-0.5, 0.5, (70, 3))
    got = lwr_predict(X[:50], y[:50], p[:50], X[50:], p[50:], tau=0.3)
    np.testing.assert_allclose(got, _unit(y[50:]), atol=1e-9)  # noiseless: exact everywhere
    with pytest.raises(ValueError, match="d and n must agree"):
        lwr_predict(X[:50], y[:50], p[:50], X[50:, :3], p[50:])
    with pytest.raises(ValueError, match=r"y must be \(50, 6\)"):
        fit(X[:50], y[:50, :3])


def test_closed_form_signals_singular_and_fit_falls_back_to_descent():
    X, y, _ = _ellipsoid_data(80, seed=2)
    result = fit_linear(X, y)
    assert isinstance(result, Failed) and not result
    assert "condition number" in result.reason
    theta, info = fit(X, y, full_output=True)
    assert info["method"] == "gradient descent" and theta.shape == (26,)
    assert np.all(np.isfinite(theta))
    # a well-conditioned problem takes the closed form
    Xl, _, yl = _linear_data()
    assert fit(Xl, yl, full_output=True)[1]["method"] == "closed form"


def _literal_descent(X, y, alpha, iterations):
    """The paper's update, theta_j := theta_j - alpha sum_i X_j^(i)T (X^(i) theta - y^(i))."""
    theta = np.zeros(X.shape[2])
    for _ in range(iterations):
        residual = np.einsum("mij,j->mi", X, theta) - y
        theta = theta - alpha * np.einsum("mij,mi->j", X, residual)
    return theta


@pytest.mark.parametrize("alpha", [None, 3e-3])
def test_descent_is_the_papers_loop(alpha):
    X, _, y = _linear_data(m=40, n=5, seed=3)
    L = np.linalg.eigvalsh(np.einsum("mij,mik->jk", X, X)).max()
    step = 1.0 / L if alpha is None else alpha
    for iterations in (0, 1, 7, 300):
        expected = _literal_descent(X, y, step, iterations)
        got = fit_gradient_descent(X, y, alpha=alpha, iterations=iterations, tol=0.0)
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)


def test_descent_converges_to_the_closed_form():
    X, _, y = _linear_data(m=80, n=6, seed=4)
    y = y + np.random.default_rng(5).normal(0, 0.1, y.shape)  # inconsistent: a real minimum
    closed = fit_linear(X, y)
    theta, info = fit_gradient_descent(X, y, full_output=True)
    assert info["converged"] and 0 < info["iterations"] < models.ITERATIONS
    np.testing.assert_allclose(theta, closed, rtol=1e-9)
    # the paper's step on orthonormal (planar) features of 80 examples converges too
    frames = Rotation.random(80, random_state=6).as_matrix()
    labels = _unit(frames @ [0.2, 0.3, 0.9] + np.random.default_rng(7).normal(0, 0.1, (80, 3)))
    theta, info = fit_gradient_descent(frames, labels, alpha=PAPER_ALPHA, full_output=True)
    assert info["converged"]
    np.testing.assert_allclose(theta, fit_linear(frames, labels), rtol=1e-9)


def test_descent_on_singular_equations_reaches_the_minimum_norm_solution():
    X, _, y = _linear_data(m=50, n=3, seed=8)
    X = np.concatenate([X, X[:, :, :1], -X[:, :, 1:2]], axis=2)  # a repeated, a negated column
    y = y + np.random.default_rng(9).normal(0, 0.1, y.shape)
    assert isinstance(fit_linear(X, y), Failed)
    theta, info = fit(X, y, full_output=True)
    assert info["method"] == "gradient descent" and info["converged"]
    minimum_norm = np.linalg.lstsq(X.reshape(-1, 5), y.ravel(), rcond=None)[0]
    np.testing.assert_allclose(theta, minimum_norm, rtol=1e-9, atol=1e-12)


def test_a_diverging_step_is_refused():
    X, _, y = _linear_data(seed=10)
    with pytest.raises(ConfigError, match="diverge"):
        fit_gradient_descent(X, y, alpha=1.0)


def test_predict_normalises_and_marks_zero_predictions():
    X, theta, y = _linear_data(m=10, n=3, seed=11)
    np.testing.assert_allclose(predict(X, theta), _unit(y))
    X[0] = 0.0
    pred = predict(X, theta)
    assert np.all(np.isnan(pred[0])) and np.all(np.isfinite(pred[1:]))
    per_example = np.repeat(theta[None], 10, axis=0)
    np.testing.assert_array_equal(predict(X, per_example), pred)


def test_gaussian_weights_are_the_standard_decaying_ones():
    p = np.array([[0.0, 0, 0], [0.8, 0, 0], [0, 1.6, 0]])
    w = gaussian_weights(p, np.zeros(3), tau=0.8)
    np.testing.assert_allclose(w, np.exp([0.0, -0.5, -2.0]))
    assert gaussian_weights(p, np.zeros((4, 3))).shape == (4, 3)


def test_boundary_weights_favour_the_querys_side():
    p = np.array([[0.1, 0, 0], [0.34, 0, 0], [0.36, 0, 0], [0.6, 0, 0]])
    inside = boundary_weights(p, np.array([0.2, 0, 0]), k=30)
    outside = boundary_weights(p, np.array([0, 0.5, 0]), k=30)
    np.testing.assert_allclose(
        inside, 1 / (1 + np.exp(30 * (np.array([0.1, 0.34, 0.36, 0.6]) - 0.35)))
    )
    np.testing.assert_allclose(outside, 1 - inside)
    assert np.all(inside[:2] > 0.5) and np.all(inside[2:] < 0.5)
    np.testing.assert_array_equal(boundary_weights(p, np.array([0.35, 0, 0]), k=30), 0.5)
    steep = boundary_weights(p, np.zeros(3), k=1e6)  # no overflow warning
    np.testing.assert_array_equal(steep, [1.0, 1.0, 0.0, 0.0])


def test_weighted_fit_with_zero_one_weights_is_the_fit_of_the_subset():
    X, _, y = _linear_data(m=40, n=4, seed=12)
    y = y + np.random.default_rng(13).normal(0, 0.1, y.shape)
    w = (np.arange(40) % 3 == 0).astype(float)
    np.testing.assert_allclose(fit_weighted(X, y, w), fit_linear(X[w > 0], y[w > 0]), rtol=1e-10)
    Xe, ye, _ = _ellipsoid_data(60, seed=14, unit=True)
    theta, info = fit_weighted(Xe, ye, np.ones(60), full_output=True)
    assert info["method"] == "gradient descent"
    np.testing.assert_allclose(theta, fit(Xe, ye), rtol=1e-8, atol=1e-10)


def _planar_data(m, seed):
    rng = np.random.default_rng(seed)
    frames = Rotation.random(m, random_state=seed).as_matrix()
    points = rng.uniform(-0.6, 0.6, (m, 3))
    y = _unit(frames[:, :, 2] + 0.5 * points + rng.normal(0, 0.05, (m, 3)))
    return orient(frames, "oracle", labels=y), y, points


@pytest.mark.parametrize("kind", ["planar", "ellipsoid", "unit ellipsoid"])
def test_lwr_with_a_huge_bandwidth_is_plain_regression(kind):
    X, y, p = (
        _planar_data(80, 15)
        if kind == "planar"
        else _ellipsoid_data(80, 15, unit=kind == "unit ellipsoid")
    )
    train, query = slice(0, 60), slice(60, 80)
    expected = predict(X[query], fit(X[train], y[train]))
    got = lwr_predict(X[train], y[train], p[train], X[query], p[query], tau=1e6)
    np.testing.assert_array_less(angle_error_deg(got, expected), 1e-6)


@pytest.mark.parametrize("weights", ["gaussian", "boundary"])
def test_vectorised_lwr_is_one_weighted_fit_per_query(weights, monkeypatch):
    X, y, p = _ellipsoid_data(70, 16, unit=True)
    train, query = slice(0, 50), slice(50, 70)
    w = (
        gaussian_weights(p[train], p[query], 0.3)
        if weights == "gaussian"
        else boundary_weights(p[train], p[query], k=30)
    )
    expected = np.array(
        [predict(X[query][i : i + 1], fit_weighted(X[train], y[train], w[i]))[0] for i in range(20)]
    )
    got = lwr_predict(
        X[train], y[train], p[train], X[query], p[query], weights=weights, tau=0.3, k=30
    )
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)
    given = lwr_predict(X[train], y[train], p[train], X[query], p[query], weights=w)
    np.testing.assert_array_equal(given, got)
    monkeypatch.setattr(models, "_CHUNK_ENTRIES", 3 * 26 * 26)  # several chunks of 3 queries
    np.testing.assert_allclose(
        lwr_predict(
            X[train], y[train], p[train], X[query], p[query], weights=weights, tau=0.3, k=30
        ),
        got,
        rtol=1e-9,
        atol=1e-12,
    )  # chunks change BLAS's summation order


def test_lwr_follows_a_mapping_that_changes_with_position():
    # The closing direction is the first component inside 0.35 m and the third beyond it:
    # one linear model cannot fit both, the boundary-weighted one can.
    rng = np.random.default_rng(17)
    m = 400
    frames = Rotation.random(m, random_state=17).as_matrix()
    radius = rng.uniform(0.1, 0.6, m)
    points = radius[:, None] * _unit(rng.normal(size=(m, 3)))
    y = np.where((radius < 0.35)[:, None], frames[:, :, 0], frames[:, :, 2])
    X = orient(frames, "oracle", labels=y)
    train, query = slice(0, 300), slice(300, m)
    lr = angle_error_deg(predict(X[query], fit(X[train], y[train])), y[query])
    lwr = angle_error_deg(
        lwr_predict(
            X[train], y[train], points[train], X[query], points[query], weights="boundary", k=200
        ),
        y[query],
    )
    assert np.median(lwr) < 5 < np.median(lr)


def test_lwr_without_any_weight_predicts_nothing():
    X, y, p = _planar_data(20, 18)
    pred = lwr_predict(X[:10], y[:10], p[:10], X[10:], p[10:], weights=np.zeros((10, 10)))
    assert np.all(np.isnan(pred))
