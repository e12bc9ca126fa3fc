"""k-fold cross validation of the closing-direction models (paper Sec. IV: 20 folds).

Features are oriented by the caller BEFORE cross validation (`features.orient`). With the
paper's "oracle" orientation each example's own label orients its features, for the
training and the held-out examples alike, as the paper did; its errors are then optimistic.
The sign-free model (`topgrasp.learn.signfree`) needs no orientation: it regresses y y^T.
"""

from __future__ import annotations

import numpy as np

from topgrasp.errors import ConfigError
from topgrasp.learn import models
from topgrasp.learn.settings import MODELS, WEIGHTS
from topgrasp.learn.signfree import outer_targets, principal_direction


def kfold(n: int, folds: int = 20, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded k-fold split of n examples.

    returns : `folds` pairs (train_idx, test_idx), sorted int64 arrays; every index is in
        exactly one test set, the test sets differ in size by at most one, and each train set
        is the complement of its test set. Same (n, folds, seed) = same split.
    """
    if not (isinstance(folds, (int, np.integer)) and 2 <= folds <= n):
        raise ConfigError(f"folds must be an integer in [2, n = {n}], got {folds!r}")
    order = np.random.default_rng(seed).permutation(n)
    split = []
    for test in np.array_split(order, folds):
        mask = np.ones(n, bool)
        mask[test] = False
        split.append((np.flatnonzero(mask), np.sort(test)))
    return split


def cross_validate(
    features: np.ndarray,
    y: np.ndarray,
    points: np.ndarray,
    model: str = "lr",
    weights: str = "gaussian",
    folds: int = 20,
    seed: int = 0,
    tau: float = models.TAU,
    k: float = models.BOUNDARY_K,
    radius: float = models.RADIUS,
    alpha: float | None = None,
    iterations: int = models.ITERATIONS,
    tol: float = models.TOL,
    sign_free: bool = False,
    descriptors: np.ndarray | None = None,
) -> dict:
    """Cross-validated sign-free angle error of linear or locally weighted regression.

    features : (m, 3, n) feature matrices, already oriented, or (m, 6, n) with sign_free;
    y : (m, 3) labels; points : (m, 3) grasp points (the weights of "lwr" use them)
    model : "lr" (one `models.fit` per fold) or "lwr" (`models.lwr_predict`, one weighted
        fit per held-out example)
    weights, tau, k, radius : for "lwr": "gaussian" (tau), "boundary" (k, radius) or
        "geometry" (`models.geometry_weights` over `descriptors`, (m, c))
    sign_free : regress svec(y y^T) instead of y and predict its principal direction
        (`topgrasp.learn.signfree`); the features must then have 6 rows
    alpha, iterations, tol : for gradient descent where the normal equations are singular
    returns : dict
        mean_error_deg, median_error_deg : over all examples (the paper reports the error
            of its 20-fold cross validation), NaN-free: an undefined prediction is counted
            in n_undefined and left out
        fold_mean_error_deg : (folds,) list, the mean error of each fold
        errors_deg : (m,) array, each example's error when it was held out
        n, folds, model, weights
        n_gradient_descent : fits (folds for "lr", held-out examples for "lwr") that used
            gradient descent instead of the closed form; n_not_converged : of those, how
            many stopped at `iterations` before reaching `tol`
        n_undefined : examples with no predicted direction (zero prediction)
    """
    if model not in MODELS:
        raise ConfigError(f"model must be one of {', '.join(map(repr, MODELS))}; got {model!r}")
    if model == "lwr" and weights not in WEIGHTS:
        raise ConfigError(
            f"weights must be one of {', '.join(map(repr, WEIGHTS))}; got {weights!r}"
        )
    features = np.asarray(features, dtype=float)
    y = np.asarray(y, dtype=float)
    points = np.asarray(points, dtype=float)
    m = len(features)
    if y.shape != (m, 3) or points.shape != (m, 3):
        raise ValueError(f"y and points must be ({m}, 3), got {y.shape} and {points.shape}")
    targets = outer_targets(y) if sign_free else y
    decode = principal_direction if sign_free else (lambda pred: pred)
    geometry = model == "lwr" and weights == "geometry"
    if geometry:
        descriptors = None if descriptors is None else np.asarray(descriptors, dtype=float)
        if descriptors is None or descriptors.ndim != 2 or len(descriptors) != m:
            raise ValueError(
                f"weights 'geometry' need descriptors (m, c), one row per example (m = {m})"
            )
    errors = np.full(m, np.nan)
    fold_means = []
    descents = not_converged = 0
    for train, test in kfold(m, folds, seed):
        if model == "lr":
            theta, info = models.fit(
                features[train], targets[train], alpha, iterations, tol, full_output=True
            )
            pred = models.predict(features[test], theta)
            gd = info["method"] == "gradient descent"
            descents += gd
            not_converged += gd and not info["converged"]
        else:
            w = (
                models.geometry_weights(descriptors[train], descriptors[test])
                if geometry
                else weights
            )
            pred, info = models.lwr_predict(
                features[train],
                targets[train],
                points[train],
                features[test],
                points[test],
                weights=w,
                tau=tau,
                k=k,
                radius=radius,
                alpha=alpha,
                iterations=iterations,
                tol=tol,
                full_output=True,
            )
            gd = ~info["closed_form"]
            descents += int(gd.sum())
            not_converged += int((gd & ~info["converged"]).sum())
        errors[test] = models.angle_error_deg(decode(pred), y[test])
        fold_means.append(_mean(errors[test]))
    defined = errors[np.isfinite(errors)]
    return {
        "mean_error_deg": _mean(defined),
        "median_error_deg": float(np.median(defined)) if len(defined) else float("nan"),
        "fold_mean_error_deg": fold_means,
        "errors_deg": errors,
        "n": m,
        "folds": folds,
        "model": model,
        "weights": weights if model == "lwr" else None,
        "n_gradient_descent": int(descents),
        "n_not_converged": int(not_converged),
        "n_undefined": int(m - len(defined)),
    }


def _mean(values: np.ndarray) -> float:
    """Mean of the finite values; NaN (without numpy's empty-slice warning) if none."""
    values = values[np.isfinite(values)]
    return float(values.mean()) if len(values) else float("nan")
