"""k-fold cross validation: the split's guarantees and known answers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from topgrasp.errors import ConfigError
from topgrasp.learn.crossval import cross_validate, kfold
from topgrasp.learn.features import ellipsoid_features, orient
from topgrasp.learn.models import angle_error_deg, fit, predict


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@pytest.mark.parametrize("n, folds", [(80, 20), (10_000, 20), (23, 5), (2, 2)])
def test_kfold_tests_every_example_exactly_once(n, folds):
    split = kfold(n, folds, seed=3)
    assert len(split) == folds
    tested = np.concatenate([test for _, test in split])
    np.testing.assert_array_equal(np.sort(tested), np.arange(n))
    sizes = [len(test) for _, test in split]
    assert max(sizes) - min(sizes) <= 1
    for train, test in split:
        assert len(np.intersect1d(train, test)) == 0 and len(train) + len(test) == n


def test_kfold_is_deterministic_under_its_seed():
    a, b, c = kfold(50, 10, seed=7), kfold(50, 10, seed=7), kfold(50, 10, seed=8)
    assert all(np.array_equal(x[1], y[1]) for x, y in zip(a, b))
    assert not all(np.array_equal(x[1], y[1]) for x, y in zip(a, c))
    with pytest.raises(ConfigError, match="folds"):
        kfold(5, 6)


def _data(m, seed, kind="planar", noise=0.05):
    """Oracle-oriented features whose labels are a fixed positive combination of them."""
    rng = np.random.default_rng(seed)
    frames = Rotation.random(m, random_state=seed).as_matrix()
    points = rng.uniform(-0.6, 0.6, (m, 3))
    y = _unit(frames @ np.array([0.1, 0.2, 1.0]) + rng.normal(0, noise, (m, 3)))
    oriented = orient(frames, "oracle", labels=y)
    if kind == "planar":
        return oriented, y, points
    values = np.sort(rng.uniform(1e-5, 1e-3, (m, 3)), axis=1)[:, ::-1]
    return ellipsoid_features(values, oriented, unit=True), y, points


def test_noiseless_linear_labels_have_no_error():
    X, y, p = _data(80, 0, noise=0.0)
    for model in ("lr", "lwr"):
        result = cross_validate(X, y, p, model=model)
        assert result["mean_error_deg"] < 1e-6 and result["n"] == 80


def test_lr_errors_are_those_of_each_fold_fit():
    X, y, p = _data(80, 1, noise=0.2)
    result = cross_validate(X, y, p, model="lr", folds=20, seed=4)
    expected = np.empty(80)
    for train, test in kfold(80, 20, seed=4):
        expected[test] = angle_error_deg(predict(X[test], fit(X[train], y[train])), y[test])
    np.testing.assert_allclose(result["errors_deg"], expected, rtol=1e-12)
    assert result["mean_error_deg"] == pytest.approx(expected.mean())
    assert result["median_error_deg"] == pytest.approx(np.median(expected))
    assert len(result["fold_mean_error_deg"]) == 20
    assert result["n_gradient_descent"] == 0 and result["n_undefined"] == 0


@pytest.mark.parametrize("kind", ["planar", "ellipsoid"])
@pytest.mark.parametrize(
    "model, weights", [("lr", "gaussian"), ("lwr", "gaussian"), ("lwr", "boundary")]
)
def test_cross_validation_is_deterministic(kind, model, weights):
    X, y, p = _data(80, 2, kind, noise=0.3)
    a = cross_validate(X, y, p, model=model, weights=weights, seed=5)
    b = cross_validate(X, y, p, model=model, weights=weights, seed=5)
    np.testing.assert_array_equal(a["errors_deg"], b["errors_deg"])
    assert 0 < a["mean_error_deg"] < 90
    if kind == "ellipsoid":  # singular normal equations: every fit descended
        assert a["n_gradient_descent"] == (20 if model == "lr" else 80)


def test_cross_validate_rejects_bad_requests():
    X, y, p = _data(30, 3)
    with pytest.raises(ConfigError, match="model must be one of"):
        cross_validate(X, y, p, model="svm")
    with pytest.raises(ConfigError, match="weights must be one of"):
        cross_validate(X, y, p, model="lwr", weights="uniform")
    with pytest.raises(ValueError, match="points"):
        cross_validate(X, y, p[:10])
