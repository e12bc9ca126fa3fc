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

# "ellipsoid-unit": the 26 ellipsoid normals scaled to unit length, directions only: the
# paper's lengths scale as 1 / eigenvalue (metres^-2), which swamps the regressions.
FEATURES = ("planar", "ellipsoid", "ellipsoid-unit")
ORIENTATIONS = ("none", "oracle", "label-free")
NEIGHBOURS = 30  # k: the paper does not give its value


@dataclass(frozen=True, eq=False)
class Examples:
    """X : (m, 3, n) feature matrices; y : (m, 3) unit labels; positions : (m, 3) metres
    from the robot base (the LWR weights' positions)."""

    X: np.ndarray
    y: np.ndarray
    positions: np.ndarray


def feature_matrices(cloud: np.ndarray, points: np.ndarray, base: np.ndarray, features: str,
                     orientation: str, k: int = NEIGHBOURS,
                     labels: np.ndarray | None = None) -> np.ndarray:
    """(G, 3, n) feature matrices at (G, 3) grasp points of one (N, 3) cloud.

    base : (3,) the robot base (the label-free orientation's reference); labels : (G, 3),
    for the oracle orientation only.
    """
    if features not in FEATURES:
        raise ValueError(f"features must be one of {FEATURES}; got {features!r}")
    if orientation not in ORIENTATIONS:
        raise ValueError(f"orientation must be one of {ORIENTATIONS}; got {orientation!r}")
    values, vectors = local_geometry(neighbourhood(cloud, points, min(k, len(cloud))))
    if orientation == "oracle":
        vectors = orient(vectors, "oracle", labels=labels)
    elif orientation == "label-free":
        vectors = orient(vectors, "sensor", reference=base, points=points)
    if features == "planar":
        return planar_features(vectors)
    return ellipsoid_features(values, vectors, unit=features == "ellipsoid-unit")


def examples(data: Dataset, features: str = "planar", orientation: str = "none",
             k: int = NEIGHBOURS) -> Examples:
    """The data set's examples, with the features and orientation asked for."""
    bases = np.nan_to_num(data.robot_base, nan=0.0)  # no base given: the sensor, the origin
    n = 3 if features == "planar" else 26
    X = np.zeros((len(data), 3, n))
    for s, cloud in enumerate(data.clouds):
        rows = np.flatnonzero(data.scene == s)
        if len(rows):
            X[rows] = feature_matrices(cloud, data.points[rows], bases[s], features,
                                       orientation, k, data.labels[rows])
    return Examples(X=X, y=data.labels, positions=data.points - bases[data.scene])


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
             f"(the paper's modified PCA). 'ellipsoid, unit' is not the paper's: its 26 "
             f"normals scaled to unit length.", "",
             "| | planar | ellipsoid | ellipsoid, unit |", "|---|---|---|---|"]
    for r in doc["rows"]:
        paper = r["paper"] or {}
        cell = lambda f: f"{r[f]:.1f}" + (f" ({paper[f]})" if f in paper else "")  # noqa: E731
        mark = " *" if r["reads_test_labels"] else ""
        lines.append(f"| {r['row']}{mark} | {cell('planar')} | {cell('ellipsoid')} | "
                     f"{cell('ellipsoid-unit')} |")
    return "\n".join(lines) + "\n"


# -- a trained model, for predictions on new grasps (detect's orientation stage) --------

MODEL_SCHEMA = "topgrasp.orientation_model"


def train(data: Dataset, features: str = "planar", model: str = "lwr",
          weights: str = "gaussian", orientation: str = "label-free", k: int = NEIGHBOURS,
          tau: float = models.TAU, boundary_k: float = models.BOUNDARY_K) -> dict:
    """A JSON-able model: LR's parameters, or LWR's training examples (it fits per query).

    The oracle orientation cannot be trained for use: it needs each new grasp's label.
    """
    if orientation == "oracle":
        raise ValueError("the oracle orientation reads the label of every grasp it orients, "
                         "which a new grasp does not have; train with 'label-free' or 'none'")
    ex = examples(data, features, orientation, k)
    doc = {"schema": MODEL_SCHEMA, "version": 1, "features": features, "model": model,
           "weights": weights if model == "lwr" else None, "orientation": orientation,
           "neighbours": k, "tau": tau, "boundary_k": boundary_k, "examples": len(data),
           "dataset": str(data.folder)}
    if model == "lr":
        doc["theta"] = models.fit(ex.X, ex.y).tolist()
    else:
        doc["train"] = {"X": ex.X.tolist(), "y": ex.y.tolist(),
                        "positions": ex.positions.tolist()}
    return doc


def predict_closing(model: dict, cloud: np.ndarray, points: np.ndarray,
                    base: np.ndarray) -> np.ndarray:
    """(G, 3) unit closing directions a trained `model` predicts at (G, 3) grasp points."""
    X = feature_matrices(cloud, points, base, model["features"], model["orientation"],
                         model["neighbours"])
    if model["model"] == "lr":
        return models.predict(X, np.array(model["theta"]))
    train = model["train"]
    return models.lwr_predict(np.array(train["X"]), np.array(train["y"]),
                              np.array(train["positions"]), X, points - base,
                              weights=model["weights"], tau=model["tau"], k=model["boundary_k"])


def approach_for(closing: np.ndarray, point: np.ndarray, base: np.ndarray,
                 up: np.ndarray) -> np.ndarray | None:
    """The approach the paper's section III.A derives from a closing direction: in the
    vertical plane through the base and the grasp point, perpendicular to the closing
    direction's projection onto it, pointing down or away from the base; None when that
    projection vanishes."""
    outward = point - base
    outward = outward - (outward @ up) * up
    if np.linalg.norm(outward) < 1e-9:
        return None
    outward /= np.linalg.norm(outward)
    in_plane = (closing @ outward) * outward + (closing @ up) * up
    if np.linalg.norm(in_plane) < 1e-6:
        return None
    in_plane /= np.linalg.norm(in_plane)
    normal = np.cross(outward, up)  # the plane's normal; rotate in_plane by 90 deg within it
    approach = np.cross(normal, in_plane)
    if approach @ up > 1e-9 or (abs(approach @ up) <= 1e-9 and approach @ outward < 0):
        approach = -approach
    return approach


def load_model(path) -> dict:
    """A model file written by `topgrasp learn train`; InputError naming it otherwise."""
    from pathlib import Path

    from topgrasp.errors import InputError
    from topgrasp.io.jsonfile import read_json

    if not Path(path).exists():
        raise InputError(f"{path}: no such model file")
    doc = read_json(path, allow_nan=True)  # `learn train` writes what numpy computed
    if not isinstance(doc, dict) or doc.get("schema") != MODEL_SCHEMA or doc.get("version") != 1:
        raise InputError(f"{path}: not a topgrasp orientation model (schema {MODEL_SCHEMA} "
                         f"version 1; 'topgrasp learn train' writes one)")
    missing = [key for key in ("features", "model", "orientation", "neighbours")
               if key not in doc] + [key for key in (["theta"] if doc.get("model") == "lr"
                                                     else ["train", "weights"]) if key not in doc]
    if missing:
        raise InputError(f"{path}: model file lacks {', '.join(missing)}")
    return doc
