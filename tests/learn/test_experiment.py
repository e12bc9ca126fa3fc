"""The paper's experiment on the shipped labelled set, and the `topgrasp learn` commands."""

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cli.main import app
from topgrasp.learn.experiment import examples, table, table_markdown
from topgrasp.learn.labels import load_dataset
from topgrasp.learn.settings import FEATURES

LABELS = Path(__file__).resolve().parents[2] / "data" / "samples" / "grasp_labels"


@pytest.fixture(scope="module")
def data():
    return load_dataset(LABELS)


@pytest.fixture(scope="module")
def table_doc(data):
    return table(data)


def test_examples_shapes_and_oracle_orientation(data):
    planar = examples(data, "planar", "oracle")
    assert planar.X.shape == (len(data), 3, 3)
    # the oracle flips every component to within 90 degrees of its label
    assert (np.einsum("min,mi->mn", planar.X, planar.y) >= -1e-12).all()
    ellipsoid = examples(data, "ellipsoid", "label-free")
    assert ellipsoid.X.shape == (len(data), 3, 26) and np.isfinite(ellipsoid.X).all()
    # positions are taken from the robot base: the set lies 0.2 to 0.6 m from it
    r = np.linalg.norm(planar.positions, axis=1)
    assert r.min() > 0.19 and r.max() < 0.61


def test_table_has_every_cell_and_is_deterministic(data, table_doc):
    names = [r["row"] for r in table_doc["rows"]]
    assert names[0].startswith("No learning") and names[1:5] == [
        "LR",
        "LR (modified PCA)",
        "LWR (modified PCA, standard weights)",
        "LWR (modified PCA, special weights)",
    ]
    assert any(r["orientation"] == "label-free" for r in table_doc["rows"])
    for r in table_doc["rows"]:
        for f in FEATURES:
            if r["orientation"] == "sign-free" and f != "planar":
                assert r[f] is None  # the sign-free frame is built from the planar PCA
            else:
                assert 0.0 <= r[f] <= 90.0
    assert table(data) == table_doc


def test_table_shows_the_papers_qualitative_findings(table_doc):
    rows = {r["row"]: r for r in table_doc["rows"]}
    # without orientation the errors are large; the oracle orientation cuts them
    assert rows["LR"]["planar"] > 40 and rows["LR"]["ellipsoid"] > 40
    for f in FEATURES:
        assert rows["LR (modified PCA)"][f] < rows["LR"][f] - 10
    assert rows["LR (modified PCA)"]["reads_test_labels"]
    assert "Rows marked * read the test examples' labels" in table_markdown(table_doc)


def test_unit_ellipsoid_normals_learn_what_the_papers_lengths_hide(table_doc):
    """The paper's ellipsoid normals scale as 1 / eigenvalue, which swamps the regressions;
    as directions only they do as well as the planar features (measured 25.3 vs 37.2 deg)."""
    oracle = {r["row"]: r for r in table_doc["rows"]}["LR (modified PCA)"]
    assert oracle["ellipsoid-unit"] < oracle["ellipsoid"] - 5
    assert abs(oracle["ellipsoid-unit"] - oracle["planar"]) < 5
    assert "| ellipsoid, unit |" in table_markdown(table_doc)


def test_the_baseline_row_is_the_best_constant_principal_component(data, table_doc):
    from topgrasp.learn.features import local_geometry, neighbourhood
    from topgrasp.learn.models import angle_error_deg

    errors = np.zeros((len(data), 3))
    for s, cloud in enumerate(data.clouds):
        rows = np.flatnonzero(data.scene == s)
        _, vectors = local_geometry(neighbourhood(cloud, data.points[rows], 30))
        for j in range(3):
            errors[rows, j] = angle_error_deg(vectors[:, :, j], data.labels[rows])
    per = errors.mean(axis=0)
    baseline = table_doc["rows"][0]
    assert baseline["baseline"]["component"] == int(np.argmin(per)) + 1 == 2
    for f in FEATURES:
        assert baseline[f] == pytest.approx(per.min(), abs=1e-9)
    assert 40 < per.min() < 50  # the 45.0: about what a random direction gives
    assert "| No learning: principal component 2 for every example | 45.0 |" in table_markdown(
        table_doc
    )


def test_a_label_free_row_beats_the_oracle_rows(table_doc):
    """Issue 11's done-criterion: the sign-free model with local-geometry weights, which
    reads no test label, is below every row that does (measured 16.3 deg against 24.4 to
    37.2) and far below the no-learning baseline (45.0)."""
    rows = {r["row"]: r for r in table_doc["rows"]}
    best = rows["LWR (sign-free, local-geometry weights)"]
    assert not best["reads_test_labels"] and best["orientation"] == "sign-free"
    oracle = [r[f] for r in table_doc["rows"] if r["reads_test_labels"] for f in FEATURES]
    assert best["planar"] < min(oracle) - 5
    assert best["planar"] < table_doc["rows"][0]["planar"] - 20
    # the frame alone already helps: sign-free LR beats every row that reads no label
    label_free = [
        r[f]
        for r in table_doc["rows"]
        if r["orientation"] in ("none", "label-free")
        for f in FEATURES
    ]
    assert rows["LR (sign-free)"]["planar"] < min(label_free) - 10


def test_learn_commands(tmp_path):
    runner = CliRunner()
    cv = runner.invoke(app, ["learn", "cv", str(LABELS), "--orient", "oracle", "--folds", "5"])
    assert cv.exit_code == 0 and "5-fold: mean error" in cv.stdout and "reads the test" in cv.stdout
    out = runner.invoke(app, ["learn", "table", str(LABELS), "-o", str(tmp_path)])
    assert out.exit_code == 0
    doc = json.loads((tmp_path / "table.json").read_text())
    assert doc["schema"] == "topgrasp.learn_table" and len(doc["rows"]) == 12
    assert (tmp_path / "table.md").read_text() == out.stdout
    bad = runner.invoke(app, ["learn", "cv", str(LABELS), "--model", "svm"])
    assert bad.exit_code == 2 and bad.stderr.startswith(
        "topgrasp: invalid value for '--model': 'svm' is not one of 'lr', 'lwr'"
    )
    sign_free = runner.invoke(
        app,
        [
            "learn",
            "cv",
            str(LABELS),
            "--orient",
            "sign-free",
            "--model",
            "lwr",
            "--weights",
            "geometry",
        ],
    )
    assert (
        sign_free.exit_code == 0 and "80 examples, 20-fold: mean error 16.3 deg" in sign_free.stdout
    )
    planar_only = runner.invoke(
        app, ["learn", "cv", str(LABELS), "--orient", "sign-free", "--features", "ellipsoid"]
    )
    assert planar_only.exit_code == 2 and "planar" in planar_only.stderr
    missing = runner.invoke(app, ["learn", "table", str(tmp_path / "nope")])
    assert missing.exit_code == 1 and "nope" in missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1


def _robot_beside(scene_doc, reach=0.4):
    """robot.sensor_to_robot for a robot placed as the training set's: its base on the table,
    `reach` metres from the grasps' mean centre towards the sensor (the generated camera looks
    over the base at the objects), z up along the table's normal."""
    n = np.array(scene_doc["table"]["normal"])
    offset = scene_doc["table"]["offset"]
    centre = np.mean([g["center"] for o in scene_doc["objects"] for g in o["grasps"]], axis=0)
    centre = centre - (n @ centre + offset) * n
    away = centre + offset * n  # from the sensor's foot on the table towards the objects
    away /= np.linalg.norm(away)
    base = centre - reach * away
    R = np.stack([np.cross(away, n), away, n])  # rows: the robot's axes in the sensor frame
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, -R @ base
    return T.tolist(), base


def test_train_then_detect_reports_the_learned_orientation(tmp_path):
    """A robot-base model needs the robot placed (exit 2, one line, before any point is
    read); placed, within the 0.35 m reach, where its examples are top-down grasps across the
    rim or edge, the learned closing follows the geometric one (clutter.ply: median 10 degrees;
    predicted at the grasp centres as before, 31; with the sensor as the base, 56 overall)."""
    import jsonschema

    from topgrasp.io.results import schema

    runner = CliRunner()
    model = tmp_path / "model.json"
    trained = runner.invoke(app, ["learn", "train", str(LABELS), "-o", str(model)])
    assert trained.exit_code == 0, trained.stderr
    doc = json.loads(model.read_text())
    assert doc["schema"] == "topgrasp.orientation_model" and doc["orientation"] == "sign-free"
    assert doc["model"] == "lwr" and doc["weights"] == "geometry"  # the best label-free row
    assert doc["base"] == "robot"
    jsonschema.validate(doc, schema("orientation_model"))
    out = tmp_path / "g.json"
    scene = LABELS.parents[0] / "clutter.ply"
    unplaced = runner.invoke(
        app, ["detect", str(scene), "-o", str(out), "-q", "--orientation-model", str(model)]
    )
    assert unplaced.exit_code == 2 and not out.exists()
    assert unplaced.stderr.count("\n") == 1 and "robot.sensor_to_robot" in unplaced.stderr
    plain = runner.invoke(app, ["detect", str(scene), "-o", str(out), "-q"])
    assert plain.exit_code == 0, plain.stderr
    T, base = _robot_beside(json.loads(out.read_text()))
    # a terminal wide enough for every column (a narrow one drops the last ones, learned's)
    detected = runner.invoke(
        app,
        [
            "detect",
            str(scene),
            "-o",
            str(out),
            "--orientation-model",
            str(model),
            "--set",
            f"robot.sensor_to_robot={json.dumps(T)}",
        ],
        env={"COLUMNS": "200"},
    )
    assert detected.exit_code == 0, detected.stderr
    assert any("learn" in line for line in detected.stdout.splitlines()[:4])  # its column
    grasps = json.loads(out.read_text())
    jsonschema.validate(grasps, schema())
    learned = [(g["learned"], g["center"]) for o in grasps["objects"] for g in o["grasps"]]
    assert learned
    near = []
    for entry, centre in learned:
        closing = np.array(entry["closing"])
        assert abs(np.linalg.norm(closing) - 1) < 1e-9
        if entry["approach"] is not None:  # perpendicular to the closing direction's projection
            assert abs(np.linalg.norm(entry["approach"]) - 1) < 1e-9
        assert 0 <= entry["angle_to_geometric_deg"] <= 90
        if np.linalg.norm(np.array(centre) - base) < 0.35:
            near.append(entry["angle_to_geometric_deg"])
    assert len(near) >= 5 and np.median(near) < 20
    assert "learned closing (deg)" in out.with_suffix(".md").read_text()


def test_a_model_measures_from_the_base_it_was_trained_with(tmp_path, data):
    """No robot_base in any scene: the sensor is the base, and detect needs no transform;
    in some scenes only: refused, no one point to measure from."""
    from dataclasses import replace

    from topgrasp.errors import InputError
    from topgrasp.learn.experiment import train

    sensor = replace(data, robot_base=np.full_like(data.robot_base, np.nan))
    doc = train(sensor)
    assert doc["base"] == "sensor"
    model = tmp_path / "m.json"
    model.write_text(json.dumps(doc))
    out = tmp_path / "g.json"
    scene = LABELS.parents[0] / "seed_world.ply"
    detected = CliRunner().invoke(
        app, ["detect", str(scene), "-o", str(out), "-q", "--orientation-model", str(model)]
    )
    assert detected.exit_code == 0, detected.stderr
    mixed = data.robot_base.copy()
    mixed[0] = np.nan
    with pytest.raises(InputError, match=r"robot_base is given in 9 of 10 scenes"):
        train(replace(data, robot_base=mixed))


def test_the_sign_free_mean_ignores_signs():
    from topgrasp.algorithms.orientation import sign_free_mean

    a = np.array([1.0, 0.1, 0]) / np.linalg.norm([1.0, 0.1, 0])
    b = np.array([1.0, -0.1, 0]) / np.linalg.norm([1.0, -0.1, 0])
    mean = sign_free_mean(np.array([[a, -b], [a, [np.nan] * 3]]))
    assert np.allclose(np.abs(mean[0]), [1, 0, 0]) and np.isnan(mean[1]).all()


def test_oracle_cannot_be_trained_and_bad_models_are_refused(tmp_path):
    runner = CliRunner()
    oracle = runner.invoke(
        app, ["learn", "train", str(LABELS), "-o", str(tmp_path / "m.json"), "--orient", "oracle"]
    )
    assert oracle.exit_code == 2 and "oracle" in oracle.stderr
    assert not (tmp_path / "m.json").exists()
    (tmp_path / "bad.json").write_text("[]")
    scene = LABELS.parents[0] / "seed_world.ply"
    bad = runner.invoke(
        app,
        [
            "detect",
            str(scene),
            "-o",
            str(tmp_path / "g.json"),
            "--orientation-model",
            str(tmp_path / "bad.json"),
        ],
    )
    # read before any scene is, so a usage error (it was exit 1, after the whole pipeline)
    assert bad.exit_code == 2 and "not a topgrasp orientation model" in bad.stderr
    assert not (tmp_path / "g.json").exists()


def test_model_files_are_checked(tmp_path, data):
    from topgrasp.errors import InputError
    from topgrasp.learn.experiment import load_model, train

    doc = train(data)
    for change, message in (
        ({"orientation": "upside-down"}, "orientation: 'upside-down' is not one of"),
        (
            {"train": {k: v for k, v in doc["train"].items() if k != "descriptors"}},
            "'descriptors' is a required",
        ),
        ({"base": "table"}, "base: 'table' is not one of"),
        ({"neighbours": 2.5}, "neighbours: 2.5 is not of type 'integer'"),
        ({"version": 1}, "a version 1 model"),
        ({"spare": 1}, "'spare' was unexpected"),
    ):
        path = tmp_path / "m.json"
        path.write_text(json.dumps({**doc, **change}))
        with pytest.raises(InputError, match=message):
            load_model(path)


def test_a_trained_sign_free_model_predicts_what_it_learned(data):
    """Through the model file's path (train, then predict_closing per scene, as detect's
    stage calls it): unit directions; on its own training grasps, errors well under the
    cross-validated 16 degrees; the same whatever signs the labels were stored with."""
    from dataclasses import replace

    from topgrasp.learn.experiment import predict_closing, train
    from topgrasp.learn.models import angle_error_deg

    flipped = replace(data, labels=-data.labels)
    preds = []
    for d in (data, flipped):
        model = json.loads(json.dumps(train(d)))  # what the file holds
        pred = np.zeros((len(d), 3))
        for s, cloud in enumerate(d.clouds):
            rows = np.flatnonzero(d.scene == s)
            pred[rows] = predict_closing(model, cloud, d.points[rows], d.robot_base[s])
        preds.append(pred)
    np.testing.assert_allclose(np.linalg.norm(preds[0], axis=1), 1.0, atol=1e-9)
    np.testing.assert_array_less(angle_error_deg(preds[0], preds[1]), 1e-6)
    assert angle_error_deg(preds[0], data.labels).mean() < 12


def test_approach_lies_in_the_vertical_plane_through_the_base():
    from topgrasp.learn.experiment import approach_for

    up, base = np.array([0, 0, 1.0]), np.zeros(3)
    point = np.array([0.3, 0.1, 0.05])
    # a horizontal closing direction across the plane: approach straight down
    across = np.cross(up, point / np.linalg.norm(point))
    assert approach_for(across, point, base, up) is None  # no projection onto the plane
    along = np.array([0.3, 0.1, 0.0]) / np.linalg.norm([0.3, 0.1])
    a = approach_for(along, point, base, up)
    assert np.allclose(a, [0, 0, -1])
    vertical = approach_for(up, point, base, up)  # a vertical pinch: approach from the side
    assert np.allclose(vertical, along)


def test_generate_writes_a_set_every_learn_command_reads(tmp_path):
    runner = CliRunner()
    made = runner.invoke(
        app, ["learn", "generate", str(tmp_path / "set"), "--grasps", "16", "--seed", "3"]
    )
    assert made.exit_code == 0, made.stderr
    data = load_dataset(tmp_path / "set")
    assert len(data) == 16
    cv = runner.invoke(
        app,
        [
            "learn",
            "cv",
            str(tmp_path / "set"),
            "--folds",
            "4",
            "--model",
            "lwr",
            "--weights",
            "boundary",
            "--boundary-k",
            "10",
        ],
    )
    assert cv.exit_code == 0 and "16 examples, 4-fold" in cv.stdout
    bad = runner.invoke(app, ["learn", "cv", str(tmp_path / "set"), "--tau", "0"])
    assert bad.exit_code == 2 and "--tau" in bad.stderr
