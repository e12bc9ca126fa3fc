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
    assert [r["row"] for r in table_doc["rows"]][:4] == [
        "LR", "LR (modified PCA)", "LWR (modified PCA, standard weights)",
        "LWR (modified PCA, special weights)"]
    assert any(r["orientation"] == "label-free" for r in table_doc["rows"])
    for r in table_doc["rows"]:
        for f in FEATURES:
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


def test_learn_commands(tmp_path):
    runner = CliRunner()
    cv = runner.invoke(app, ["learn", "cv", str(LABELS), "--orient", "oracle", "--folds", "5"])
    assert cv.exit_code == 0 and "5-fold: mean error" in cv.stdout and "reads the test" in \
        cv.stdout
    out = runner.invoke(app, ["learn", "table", str(LABELS), "-o", str(tmp_path)])
    assert out.exit_code == 0
    doc = json.loads((tmp_path / "table.json").read_text())
    assert doc["schema"] == "topgrasp.learn_table" and len(doc["rows"]) == 7
    assert (tmp_path / "table.md").read_text() == out.stdout
    bad = runner.invoke(app, ["learn", "cv", str(LABELS), "--model", "svm"])
    assert bad.exit_code == 2 and bad.stderr.startswith("topgrasp: --model 'svm'")
    missing = runner.invoke(app, ["learn", "table", str(tmp_path / "nope")])
    assert missing.exit_code == 1 and "nope" in missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1
