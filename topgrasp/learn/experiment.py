"""The paper's experiment on a labelled data set: features, orientation, cross-validation.

Orientation of the principal components (the paper's section III.D):

- "none": as PCA returns them;
- "oracle": the paper's "modified PCA", each component flipped to within 90 degrees of the
  example's label, for training AND test examples, as the paper did: it reads the test
  label, so its errors are optimistic and no planner can use it on new data;
- "label-free": each component flipped to point from the grasp point towards the robot's
  base (or, where a scene gives no base, the sensor at the cloud's origin), for training
  and test alike: usable on new data, as the paper's future work asks.

Positions for the locally weighted regression's weights are the grasp points relative to
the robot base, so the "special" weights' 0.35 m reach boundary means what the paper meant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topgrasp.learn import models
from topgrasp.learn.crossval import cross_validate
from topgrasp.learn.dataset import Dataset
from topgrasp.learn.features import (ellipsoid_features, local_geometry, neighbourhood, orient,
                                     planar_features)

FEATURES = ("planar", "ellipsoid")
ORIENTATIONS = ("none", "oracle", "label-free")
NEIGHBOURS = 30  # k: the paper does not give its value


@dataclass(frozen=True, eq=False)
class Examples:
    """X : (m, 3, n) feature matrices; y : (m, 3) unit labels; positions : (m, 3) metres
    from the robot base (the LWR weights' positions)."""

    X: np.ndarray
    y: np.ndarray
    positions: np.ndarray


def examples(data: Dataset, features: str = "planar", orientation: str = "none",
             k: int = NEIGHBOURS) -> Examples:
    """The data set's examples, with the features and orientation asked for."""
    if features not in FEATURES:
        raise ValueError(f"features must be one of {FEATURES}; got {features!r}")
    if orientation not in ORIENTATIONS:
        raise ValueError(f"orientation must be one of {ORIENTATIONS}; got {orientation!r}")
    m = len(data)
    values, vectors = np.zeros((m, 3)), np.zeros((m, 3, 3))
    for s, cloud in enumerate(data.clouds):
        rows = np.flatnonzero(data.scene == s)
        if len(rows):
            values[rows], vectors[rows] = local_geometry(neighbourhood(cloud, data.points[rows],
                                                                       min(k, len(cloud))))
    base = np.nan_to_num(data.robot_base[data.scene], nan=0.0)  # no base: the sensor
    if orientation == "oracle":
        vectors = orient(vectors, "oracle", labels=data.labels)
    elif orientation == "label-free":
        vectors = np.stack([orient(vectors[i:i + 1], "sensor", reference=base[i],
                                   points=data.points[i:i + 1])[0] for i in range(m)])
    X = planar_features(vectors) if features == "planar" else ellipsoid_features(values, vectors)
    return Examples(X=X, y=data.labels, positions=data.points - base)


def cross_validation(data: Dataset, features: str = "planar", model: str = "lr",
                     weights: str = "gaussian", orientation: str = "none", folds: int = 20,
                     seed: int = 0, k: int = NEIGHBOURS, tau: float = models.TAU,
                     boundary_k: float = models.BOUNDARY_K) -> dict:
    """Cross-validated error (degrees) of one setting, with the setting recorded."""
    ex = examples(data, features, orientation, k)
    result = cross_validate(ex.X, ex.y, ex.positions, model=model, weights=weights,
                            folds=min(folds, len(data)), seed=seed, tau=tau, k=boundary_k)
    setting = {"features": features, "model": model, "orientation": orientation,
               "weights": weights if model == "lwr" else None, "folds": min(folds, len(data)),
               "seed": seed, "neighbours": k, "tau": tau, "boundary_k": boundary_k}
    return {"setting": setting, "mean_error_deg": result["mean_error_deg"],
            "median_error_deg": result["median_error_deg"], "n": result["n"]}


# The paper's Table I rows, then the same with the label-free orientation.
TABLE_ROWS = (
    ("LR", "lr", None, "none"),
    ("LR (modified PCA)", "lr", None, "oracle"),
    ("LWR (modified PCA, standard weights)", "lwr", "gaussian", "oracle"),
    ("LWR (modified PCA, special weights)", "lwr", "boundary", "oracle"),
    ("LR (label-free)", "lr", None, "label-free"),
    ("LWR (label-free, standard weights)", "lwr", "gaussian", "label-free"),
    ("LWR (label-free, special weights)", "lwr", "boundary", "label-free"),
)
PAPER = {"LR": (52.8, 56.7), "LR (modified PCA)": (16.3, 43.9),
         "LWR (modified PCA, standard weights)": (15.7, 6.1),
         "LWR (modified PCA, special weights)": (16.3, 6.1)}


def table(data: Dataset, folds: int = 20, seed: int = 0, k: int = NEIGHBOURS) -> dict:
    """Table I of the paper on `data` (mean error in degrees), plus label-free rows."""
    rows = []
    for name, model, weights, orientation in TABLE_ROWS:
        cells = {f: cross_validation(data, f, model, weights or "gaussian", orientation, folds,
                                     seed, k)["mean_error_deg"] for f in FEATURES}
        rows.append({"row": name, "model": model, "weights": weights,
                     "orientation": orientation, **cells,
                     "paper": dict(zip(FEATURES, PAPER[name])) if name in PAPER else None,
                     "reads_test_labels": orientation == "oracle"})
    return {"schema": "topgrasp.learn_table", "version": 1, "folds": min(folds, len(data)),
            "seed": seed, "neighbours": k, "examples": len(data), "dataset": str(data.folder),
            "rows": rows}


def table_markdown(doc: dict) -> str:
    lines = [f"# Table I on {doc['dataset']}", "",
             f"{doc['examples']} examples, {doc['folds']}-fold cross-validation (seed "
             f"{doc['seed']}), k = {doc['neighbours']} neighbours; mean error in degrees "
             f"(the paper's value in brackets). Rows marked * read the test examples' labels "
             f"(the paper's modified PCA).", "",
             "| | planar | ellipsoid |", "|---|---|---|"]
    for r in doc["rows"]:
        paper = r["paper"] or {}
        cell = lambda f: f"{r[f]:.1f}" + (f" ({paper[f]})" if f in paper else "")  # noqa: E731
        mark = " *" if r["reads_test_labels"] else ""
        lines.append(f"| {r['row']}{mark} | {cell('planar')} | {cell('ellipsoid')} |")
    return "\n".join(lines) + "\n"
