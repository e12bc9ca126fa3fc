"""The paper's experiment on a labelled data set: features, orientation, cross-validation.

Orientation of the principal components (the paper's section III.D):

- "none": as PCA returns them;
- "oracle": the paper's "modified PCA", each component flipped to within 90 degrees of the
  example's label, for training AND test examples, as the paper did: it reads the test
  label, so its errors are optimistic and no planner can use it on new data;
- "label-free": each component flipped to point from the grasp point towards the robot's
  base (or, where a scene gives no base, the sensor at the cloud's origin), for training
  and test alike: usable on new data, as the paper's future work asks;
- "sign-free": no signs to choose: the regression targets y y^T in a local frame that the
  viewpoint and the base orient (`topgrasp.learn.signfree`), planar geometry only.

Positions for the locally weighted regression's weights are the grasp points relative to
the robot base, so the "special" weights' 0.35 m reach boundary means what the paper meant.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from topgrasp.errors import InputError
from topgrasp.learn import models
from topgrasp.learn.crossval import cross_validate
from topgrasp.learn.features import (
    ellipsoid_features,
    local_geometry,
    neighbourhood,
    orient,
    planar_features,
)
from topgrasp.learn.labels import LABELS_FILE, Dataset
from topgrasp.learn.settings import FEATURES, NEIGHBOURS, TRAINING, LearnSettings, check
from topgrasp.learn.signfree import (
    descriptors,
    edge_frame,
    outer_targets,
    principal_direction,
    sign_free_features,
)

# Where the sign-free frame's viewpoint is: the cloud frame's origin (clouds are in their
# sensor's frame, as detect's input and the generated sets are).
SENSOR = np.zeros(3)


@dataclass(frozen=True, eq=False)
class Examples:
    """X : (m, 3, n) feature matrices ((m, 6, 6) for "sign-free"); y : (m, 3) unit labels;
    positions : (m, 3) metres from the robot base (the LWR weights' positions);
    descriptors : (m, 6) of the local geometry (the "geometry" weights compare them)."""

    X: np.ndarray
    y: np.ndarray
    positions: np.ndarray
    descriptors: np.ndarray


def feature_matrices(
    cloud: np.ndarray,
    points: np.ndarray,
    base: np.ndarray,
    features: str,
    orientation: str,
    k: int = NEIGHBOURS,
    labels: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Feature matrices and descriptors at (G, 3) grasp points of one (N, 3) cloud.

    base : (3,) the robot base (the label-free orientation's reference and the sign-free
    frame's); labels : (G, 3), for the oracle orientation only.
    returns : X (G, 3, n), or (G, 6, 6) for "sign-free" (`signfree.sign_free_features`);
        descriptors (G, 6) (`signfree.descriptors`), whatever the orientation
    """
    check({"features": features, "orientation": orientation})
    points = np.asarray(points, dtype=float)
    values, vectors = local_geometry(neighbourhood(cloud, points, min(k, len(cloud))))
    frames = edge_frame(vectors, SENSOR - points, base - points)
    described = descriptors(values, frames, points - base)
    if orientation == "sign-free":
        return sign_free_features(frames), described
    if orientation == "oracle":
        vectors = orient(vectors, "oracle", labels=labels)
    elif orientation == "label-free":
        vectors = orient(vectors, "sensor", reference=base, points=points)
    if features == "planar":
        return planar_features(vectors), described
    return ellipsoid_features(values, vectors, unit=features == "ellipsoid-unit"), described


def examples(
    data: Dataset, features: str = "planar", orientation: str = "none", k: int = NEIGHBOURS
) -> Examples:
    """The data set's examples, with the features and orientation asked for."""
    bases = np.nan_to_num(data.robot_base, nan=0.0)  # no base given: the sensor, the origin
    d, n = (6, 6) if orientation == "sign-free" else (3, 3) if features == "planar" else (3, 26)
    X = np.zeros((len(data), d, n))
    described = np.zeros((len(data), 6))
    for s, cloud in enumerate(data.clouds):
        rows = np.flatnonzero(data.scene == s)
        if len(rows):
            X[rows], described[rows] = feature_matrices(
                cloud, data.points[rows], bases[s], features, orientation, k, data.labels[rows]
            )
    return Examples(
        X=X, y=data.labels, positions=data.points - bases[data.scene], descriptors=described
    )


def cross_validation(data: Dataset, settings: LearnSettings = LearnSettings()) -> dict:
    """Cross-validated error (degrees) of one setting, with the setting recorded.

    Raises InputError naming the data set's labels.json when it has fewer than 2 grasps:
    no split leaves one to test and one to train on.
    """
    if len(data) < 2:
        raise InputError(
            f"{data.folder / LABELS_FILE}: {len(data)} labelled grasp; "
            f"cross-validation needs at least 2"
        )
    s = settings
    folds = min(s.folds, len(data))
    ex = examples(data, s.features, s.orientation, s.neighbours)
    result = cross_validate(
        ex.X,
        ex.y,
        ex.positions,
        model=s.model,
        weights=s.weights,
        folds=folds,
        seed=s.seed,
        tau=s.tau,
        k=s.boundary_k,
        sign_free=s.orientation == "sign-free",
        descriptors=ex.descriptors,
    )
    setting = {
        "features": s.features,
        "model": s.model,
        "orientation": s.orientation,
        "weights": s.weights if s.model == "lwr" else None,
        "folds": folds,
        "seed": s.seed,
        "neighbours": s.neighbours,
        "tau": s.tau,
        "boundary_k": s.boundary_k,
    }
    return {
        "setting": setting,
        "mean_error_deg": result["mean_error_deg"],
        "median_error_deg": result["median_error_deg"],
        "n": result["n"],
    }


def no_learning_baseline(data: Dataset, k: int = NEIGHBOURS) -> dict:
    """The same principal component as the closing direction of every example, the one of
    the three with the smallest mean error over the whole set: what a learner must beat.

    returns : component (1, 2 or 3, by decreasing eigenvalue), mean_error_deg (its mean
        sign-free error), per_component_deg (the mean error of each)
    Nothing is fitted but the choice of one of three, made on the whole set, not
    cross-validated (it can only flatter the baseline).
    """
    ex = examples(data, "planar", "none", k)  # planar features: the components themselves
    per = [float(models.angle_error_deg(ex.X[:, :, j], ex.y).mean()) for j in range(3)]
    best = int(np.argmin(per))
    return {"component": best + 1, "mean_error_deg": per[best], "per_component_deg": per}


# The paper's Table I rows, then the same with the label-free orientation, then the
# sign-free model (planar geometry only) with the paper's weights and with weights over the
# local geometry.
TABLE_ROWS = (
    ("LR", "lr", None, "none"),
    ("LR (modified PCA)", "lr", None, "oracle"),
    ("LWR (modified PCA, standard weights)", "lwr", "gaussian", "oracle"),
    ("LWR (modified PCA, special weights)", "lwr", "boundary", "oracle"),
    ("LR (label-free)", "lr", None, "label-free"),
    ("LWR (label-free, standard weights)", "lwr", "gaussian", "label-free"),
    ("LWR (label-free, special weights)", "lwr", "boundary", "label-free"),
    ("LR (sign-free)", "lr", None, "sign-free"),
    ("LWR (sign-free, standard weights)", "lwr", "gaussian", "sign-free"),
    ("LWR (sign-free, special weights)", "lwr", "boundary", "sign-free"),
    ("LWR (sign-free, local-geometry weights)", "lwr", "geometry", "sign-free"),
)
PAPER = {
    "LR": (52.8, 56.7),
    "LR (modified PCA)": (16.3, 43.9),
    "LWR (modified PCA, standard weights)": (15.7, 6.1),
    "LWR (modified PCA, special weights)": (16.3, 6.1),
}


def table(data: Dataset, settings: LearnSettings = LearnSettings()) -> dict:
    """Table I of the paper on `data` (mean error in degrees), plus label-free and
    sign-free rows, after a first row: the no-learning baseline (`no_learning_baseline`,
    the same in every column: it uses no features). Each row sets the features, model,
    weights and orientation; the rest of `settings` (folds, seed, neighbours, the weights'
    parameters) is every row's. A cell the setting does not have (the sign-free model on
    ellipsoid features) is None."""
    base = no_learning_baseline(data, settings.neighbours)
    rows = [
        {
            "row": f"No learning: principal component {base['component']} for every example",
            "model": None,
            "weights": None,
            "orientation": None,
            **{f: base["mean_error_deg"] for f in FEATURES},
            "paper": None,
            "reads_test_labels": False,
            "baseline": base,
        }
    ]
    for name, model, weights, orientation in TABLE_ROWS:
        cells = {
            f: (
                None
                if orientation == "sign-free" and f != "planar"
                else cross_validation(
                    data,
                    replace(
                        settings,
                        features=f,
                        model=model,
                        weights=weights or "gaussian",
                        orientation=orientation,
                    ),
                )["mean_error_deg"]
            )
            for f in FEATURES
        }
        rows.append(
            {
                "row": name,
                "model": model,
                "weights": weights,
                "orientation": orientation,
                **cells,
                "paper": dict(zip(FEATURES, PAPER[name])) if name in PAPER else None,
                "reads_test_labels": orientation == "oracle",
            }
        )
    return {
        "schema": "topgrasp.learn_table",
        "version": 1,
        "folds": min(settings.folds, len(data)),
        "seed": settings.seed,
        "neighbours": settings.neighbours,
        "examples": len(data),
        "dataset": str(data.folder),
        "rows": rows,
    }


def table_markdown(doc: dict) -> str:
    lines = [
        f"# Table I on {doc['dataset']}",
        "",
        f"{doc['examples']} examples, {doc['folds']}-fold cross-validation (seed "
        f"{doc['seed']}), k = {doc['neighbours']} neighbours; mean error in degrees "
        f"(the paper's value in brackets). Rows marked * read the test examples' labels "
        f"(the paper's modified PCA). 'ellipsoid, unit' is not the paper's: its 26 "
        f"normals scaled to unit length.",
        "",
        (
            "'No learning' answers the same principal component for every example, the "
            "best one over the whole set (no features: the same in every column); read "
            "every row against it. 'sign-free' rows regress y y^T, which has no sign, in "
            "a local frame that the viewpoint and the robot base orient, and answer its "
            "principal direction (planar geometry only: - elsewhere); 'local-geometry "
            "weights' (not the paper's) compare distance from the base, neighbourhood "
            "shape and the base's direction in that frame."
        ),
        "",
        "| | planar | ellipsoid | ellipsoid, unit |",
        "|---|---|---|---|",
    ]
    for r in doc["rows"]:
        mark = " *" if r["reads_test_labels"] else ""
        lines.append(f"| {r['row']}{mark} | " + " | ".join(_cell(r, f) for f in FEATURES) + " |")
    return "\n".join(lines) + "\n"


def _cell(row: dict, feature: str) -> str:
    """One table cell: the error, the paper's in brackets where it has one; - for none."""
    if row[feature] is None:
        return "-"
    paper = row["paper"] or {}
    return f"{row[feature]:.1f}" + (f" ({paper[feature]})" if feature in paper else "")


# -- a trained model, for predictions on new grasps (detect's orientation stage) --------

MODEL_SCHEMA = "topgrasp.orientation_model"
# 2: the file says what its positions were measured from (`base`); version 1 did not, and
# detect applied robot-base models with the sensor as the base (issue 11).
MODEL_VERSION = 2


def train(data: Dataset, settings: LearnSettings = TRAINING) -> dict:
    """A JSON-able model: LR's parameters, or LWR's training examples (it fits per query);
    of `settings`, the folds and seed (the cross-validation's) are not used.

    The default is the label-free setting with the smallest cross-validated error in
    `table`: sign-free LWR with local-geometry weights (16.3 degrees on the shipped set,
    14.3 to 17.7 on three generated ones (seeds 1 to 3), against 42 to 46 for the
    no-learning baseline and 24 to 27 for the planar oracle rows).
    The oracle orientation cannot be trained for use: it needs each new grasp's label.
    """
    check(asdict(settings), training=True)
    s = settings
    ex = examples(data, s.features, s.orientation, s.neighbours)
    doc = {
        "schema": MODEL_SCHEMA,
        "version": MODEL_VERSION,
        "features": s.features,
        "model": s.model,
        "weights": s.weights if s.model == "lwr" else None,
        "orientation": s.orientation,
        "neighbours": s.neighbours,
        "tau": s.tau,
        "boundary_k": s.boundary_k,
        "examples": len(data),
        "dataset": str(data.folder),
        "base": training_base(data),
    }
    sign_free = s.orientation == "sign-free"
    if s.model == "lr":
        doc["theta"] = models.fit(ex.X, outer_targets(ex.y) if sign_free else ex.y).tolist()
    else:
        doc["train"] = {"X": ex.X.tolist(), "y": ex.y.tolist(), "positions": ex.positions.tolist()}
        if s.weights == "geometry":
            doc["train"]["descriptors"] = ex.descriptors.tolist()
    check_model(doc, "the trained model")
    return doc


def training_base(data: Dataset) -> str:
    """ "robot" when every scene gives its robot_base, "sensor" when none does.

    What the model measures from (the distance to the base, the sign-free frame's side, the
    base's direction) must be the same point at detect time: a model trained with the arm's
    base 0.2 to 0.6 m from its grasps, applied with the sensor 1 m away as the base, answers
    from the wrong examples. A set that mixes both has no one such point: InputError.
    """
    given = np.isfinite(data.robot_base).all(axis=1)
    if given.all():
        return "robot"
    if not given.any():
        return "sensor"
    missing = [data.scene_names[s] for s in np.flatnonzero(~given)]
    raise InputError(
        f"{data.folder / LABELS_FILE}: robot_base is given in {int(given.sum())} "
        f"of {len(given)} scenes (not in {', '.join(missing[:3])}"
        f"{', ...' if len(missing) > 3 else ''}); a model needs it in all or none"
    )


def check_model(doc, where: str) -> None:
    """InputError naming `where` and the first offending field unless `doc` follows
    topgrasp/schemas/orientation_model.schema.json (train checks what it writes, load_model
    what it reads)."""
    import jsonschema

    from topgrasp.io.results import schema

    error = jsonschema.exceptions.best_match(
        jsonschema.Draft202012Validator(schema("orientation_model")).iter_errors(doc)
    )
    if error is not None:
        field = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error.path)
        raise InputError(f"{where}: {field.lstrip('.') or 'the document'}: {error.message}")


def predict_closing(
    model: dict, cloud: np.ndarray, points: np.ndarray, base: np.ndarray
) -> np.ndarray:
    """(G, 3) unit closing directions a trained `model` predicts at (G, 3) grasp points."""
    points = np.asarray(points, dtype=float)
    X, described = feature_matrices(
        cloud, points, base, model["features"], model["orientation"], model["neighbours"]
    )
    sign_free = model["orientation"] == "sign-free"
    if model["model"] == "lr":
        pred = models.predict(X, np.array(model["theta"]))
    else:
        train = model["train"]
        y = np.array(train["y"])
        weights = (
            models.geometry_weights(np.array(train["descriptors"]), described)
            if model["weights"] == "geometry"
            else model["weights"]
        )
        pred = models.lwr_predict(
            np.array(train["X"]),
            outer_targets(y) if sign_free else y,
            np.array(train["positions"]),
            X,
            points - base,
            weights=weights,
            tau=model["tau"],
            k=model["boundary_k"],
        )
    return principal_direction(pred) if sign_free else pred


def approach_for(
    closing: np.ndarray, point: np.ndarray, base: np.ndarray, up: np.ndarray
) -> np.ndarray | None:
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

    from topgrasp.io.jsonfile import read_json

    if not Path(path).exists():
        raise InputError(f"{path}: no such model file")
    doc = read_json(path, allow_nan=True)  # `learn train` writes what numpy computed
    if not isinstance(doc, dict) or doc.get("schema") != MODEL_SCHEMA:
        raise InputError(
            f"{path}: not a topgrasp orientation model (schema {MODEL_SCHEMA} "
            f"version {MODEL_VERSION}; 'topgrasp learn train' writes one)"
        )
    if doc.get("version") == 1:
        raise InputError(
            f"{path}: a version 1 model, which does not say what its positions "
            f"were measured from (the robot's base or the sensor); train it again "
            f"with 'topgrasp learn train'"
        )
    check_model(doc, str(path))
    return doc
