"""The paper's experiment on the shipped labelled set, and the `topgrasp learn` commands."""

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cli.main import app
from topgrasp.learn.dataset import load_dataset
from topgrasp.learn.experiment import FEATURES, examples, table, table_markdown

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
        "LR", "LR (modified PCA)", "LWR (modified PCA, standard weights)",
        "LWR (modified PCA, special weights)"]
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
    assert "| No learning: principal component 2 for every example | 45.0 |" in \
        table_markdown(table_doc)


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
    label_free = [r[f] for r in table_doc["rows"] if r["orientation"] in ("none", "label-free")
                  for f in FEATURES]
    assert rows["LR (sign-free)"]["planar"] < min(label_free) - 10


def test_learn_commands(tmp_path):
    runner = CliRunner()
    cv = runner.invoke(app, ["learn", "cv", str(LABELS), "--orient", "oracle", "--folds", "5"])
    assert cv.exit_code == 0 and "5-fold: mean error" in cv.stdout and "reads the test" in \
        cv.stdout
    out = runner.invoke(app, ["learn", "table", str(LABELS), "-o", str(tmp_path)])
    assert out.exit_code == 0
    doc = json.loads((tmp_path / "table.json").read_text())
    assert doc["schema"] == "topgrasp.learn_table" and len(doc["rows"]) == 12
    assert (tmp_path / "table.md").read_text() == out.stdout
    bad = runner.invoke(app, ["learn", "cv", str(LABELS), "--model", "svm"])
    assert bad.exit_code == 2 and bad.stderr.startswith(
        "topgrasp: invalid value for '--model': 'svm' is not one of 'lr', 'lwr'")
    sign_free = runner.invoke(app, ["learn", "cv", str(LABELS), "--orient", "sign-free",
                                    "--model", "lwr", "--weights", "geometry"])
    assert sign_free.exit_code == 0 and "80 examples, 20-fold: mean error 16.3 deg" in \
        sign_free.stdout
    planar_only = runner.invoke(app, ["learn", "cv", str(LABELS), "--orient", "sign-free",
                                      "--features", "ellipsoid"])
    assert planar_only.exit_code == 2 and "planar" in planar_only.stderr
    missing = runner.invoke(app, ["learn", "table", str(tmp_path / "nope")])
    assert missing.exit_code == 1 and "nope" in missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1


def test_train_then_detect_reports_the_learned_orientation(tmp_path):
    import jsonschema

    from topgrasp.io.results import schema

    runner = CliRunner()
    model = tmp_path / "model.json"
    trained = runner.invoke(app, ["learn", "train", str(LABELS), "-o", str(model)])
    assert trained.exit_code == 0, trained.stderr
    doc = json.loads(model.read_text())
    assert doc["schema"] == "topgrasp.orientation_model" and doc["orientation"] == "sign-free"
    assert doc["model"] == "lwr" and doc["weights"] == "geometry"  # the best label-free row
    out = tmp_path / "g.json"
    scene = LABELS.parents[0] / "clutter.ply"
    detected = runner.invoke(app, ["detect", str(scene), "-o", str(out), "-q",
                                   "--orientation-model", str(model)])
    assert detected.exit_code == 0, detected.stderr
    grasps = json.loads(out.read_text())
    jsonschema.validate(grasps, schema())
    learned = [g["learned"] for o in grasps["objects"] for g in o["grasps"]]
    assert learned
    for entry in learned:
        closing = np.array(entry["closing"])
        assert abs(np.linalg.norm(closing) - 1) < 1e-9
        if entry["approach"] is not None:  # perpendicular to the closing direction's projection
            assert abs(np.linalg.norm(entry["approach"]) - 1) < 1e-9
        assert 0 <= entry["angle_to_geometric_deg"] <= 90


def test_oracle_cannot_be_trained_and_bad_models_are_refused(tmp_path):
    runner = CliRunner()
    oracle = runner.invoke(app, ["learn", "train", str(LABELS), "-o", str(tmp_path / "m.json"),
                                 "--orient", "oracle"])
    assert oracle.exit_code == 2 and "oracle" in oracle.stderr
    assert not (tmp_path / "m.json").exists()
    (tmp_path / "bad.json").write_text("[]")
    scene = LABELS.parents[0] / "seed_world.ply"
    bad = runner.invoke(app, ["detect", str(scene), "-o", str(tmp_path / "g.json"),
                              "--orientation-model", str(tmp_path / "bad.json")])
    # read before any scene is, so a usage error (it was exit 1, after the whole pipeline)
    assert bad.exit_code == 2 and "not a topgrasp orientation model" in bad.stderr
    assert not (tmp_path / "g.json").exists()


def test_model_files_are_checked(tmp_path, data):
    from topgrasp.errors import InputError
    from topgrasp.learn.experiment import load_model, train

    doc = train(data)
    for change, message in (({"orientation": "upside-down"}, "orientation 'upside-down'"),
                            ({"train": {k: v for k, v in doc["train"].items()
                                        if k != "descriptors"}}, "train.descriptors")):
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
    made = runner.invoke(app, ["learn", "generate", str(tmp_path / "set"), "--grasps", "16",
                               "--seed", "3"])
    assert made.exit_code == 0, made.stderr
    data = load_dataset(tmp_path / "set")
    assert len(data) == 16
    cv = runner.invoke(app, ["learn", "cv", str(tmp_path / "set"), "--folds", "4", "--model",
                             "lwr", "--weights", "boundary", "--boundary-k", "10"])
    assert cv.exit_code == 0 and "16 examples, 4-fold" in cv.stdout
    bad = runner.invoke(app, ["learn", "cv", str(tmp_path / "set"), "--tau", "0"])
    assert bad.exit_code == 2 and "--tau" in bad.stderr
