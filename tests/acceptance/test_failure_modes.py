"""The ways real cluttered scans go wrong, each as a `topgrasp synth` scene with ground
truth (topgrasp/synth/failure_modes.py), run with the default config and scored as
`topgrasp eval` scores them. Layout seed 0 of each kind; `topgrasp eval` over
`topgrasp synth --suite failure-modes` measures all of them."""

from __future__ import annotations

import json

import jsonschema
import numpy as np
import pytest

from topgrasp.config import resolve
from topgrasp.eval.runner import evaluate_scan
from topgrasp.io.clouds import write_cloud
from topgrasp.io.results import schema
from topgrasp.model import Cloud
from topgrasp.pipeline import detect
from topgrasp.synth.failure_modes import FAILURE_MODES
from topgrasp.synth.scenes import write_failure_modes

pytestmark = pytest.mark.slow  # the whole pipeline on whole scenes: `make test-fast` skips it


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    root = tmp_path_factory.mktemp("failure_modes")
    write_failure_modes(root, seeds=[0])
    return root


@pytest.fixture(scope="module")
def scores(suite):
    """kind -> the eval row of its seed-0 scene."""
    config = resolve()
    return {
        kind: evaluate_scan(suite / kind / f"{kind}_s0.ply", suite, config)
        for kind in FAILURE_MODES
    }


# Each kind's bar, below what this commit measured (in brackets), above what the pipeline
# before it scored.
BARS = {
    "flat_support": {"table_iou": 0.9, "f_measure": 0.85},  # (0.92, 0.88); was 0.00, 0.34
    "table_edge": {"table_iou": 0.95, "precision": 0.98},  # (0.997, 1.0); was 0.00, 0.40 F
    "robot_arm": {"precision": 0.95, "f_measure": 0.93},  # (1.0, 0.96); was F 0.70
    "touching_cylinders": {"f_measure": 0.93},  # (0.97); was 0.63, 0.86 before the colour split
    "containers_oblique": {"f_measure": 0.96, "table_iou": 0.99},  # (0.99, 0.996); was 0.94,
    # 0.982 before their floors were theirs
    "low_flat": {"grasp_coverage": 1.0, "f_measure": 0.93},  # (1.0, 0.96); was 0.83, 0.87
    "dense_clutter": {"f_measure": 0.93, "table_iou": 0.9},  # (0.98, 0.98); was 0.88, 0.90
    "touching_boxes": {"f_measure": 0.95},  # (0.985); was 0.60 before the colour split
    "printed": {"f_measure": 0.95},  # (0.99)
}


@pytest.mark.parametrize("kind", BARS)
def test_each_failure_mode_scores_above_its_bar(scores, kind):
    row = scores[kind]
    assert "error" not in row, row
    got = {key: row["scores"][key] for key in BARS[kind]}
    assert all(got[key] >= bar for key, bar in BARS[kind].items()), (kind, got)


def test_containers_seen_from_the_side_stay_whole(scores):
    assert scores["containers_oblique"]["scores"]["over_segmented"] == 0


def test_what_is_printed_on_an_object_never_cuts_it(scores):
    assert scores["printed"]["scores"]["over_segmented"] == 0
    assert scores["printed"]["scores"]["under_segmented"] == 0  # the printed pair came apart


def test_the_robot_arm_is_listed_as_excluded_with_its_reason(suite, tmp_path):
    out = tmp_path / "arm.grasps.json"
    detect(suite / "robot_arm" / "robot_arm_s0.ply", resolve(), output=out)
    doc = json.loads(out.read_text())
    jsonschema.validate(doc, schema())
    assert any(e["reason"].startswith("floats above the table") for e in doc["excluded"])
    gt = json.loads((suite / "robot_arm" / "robot_arm_s0.gt.json").read_text())
    arm = gt["distractors"][0]
    assert sum(e["n_points"] for e in doc["excluded"]) >= 0.5 * arm["n_points"] / 4  # 3 mm grid


def test_every_kind_renders_its_objects_and_ground_truth(suite):
    for kind in FAILURE_MODES:
        gt = json.loads((suite / kind / f"{kind}_s0.gt.json").read_text())
        assert gt["objects"] and all(o["n_points"] > 0 for o in gt["objects"]), kind
        assert all(d["label"] == 0 for d in gt["distractors"])
    flat = json.loads((suite / "flat_support" / "flat_support_s0.gt.json").read_text())
    assert {"book", "tray", "board"} <= {o["type"] for o in flat["objects"]}
    assert not any(o["graspable"] for o in flat["objects"] if o["type"] in ("book", "board"))


def test_layouts_change_with_the_seed():
    _, a = FAILURE_MODES["touching_boxes"](0)
    _, b = FAILURE_MODES["touching_boxes"](1)
    assert [o["pose"]["x"] for o in a["objects"]] != [o["pose"]["x"] for o in b["objects"]]


def test_a_blob_of_points_with_no_plane_has_no_table(tmp_path):
    rng = np.random.default_rng(0)
    points = rng.normal(0.0, 0.12, (40000, 3)) + [0.0, 0.0, 0.8]
    write_cloud(tmp_path / "blob.ply", Cloud(points=points, index=np.arange(len(points))))
    scene = detect(tmp_path / "blob.ply", resolve())
    assert scene.status.startswith("no_table: no surface in view"), scene.status


def test_synth_refuses_a_bad_suite_or_seed_count_in_one_line(tmp_path):
    from typer.testing import CliRunner

    from cli.main import app

    for args, words in (
        (["--suite", "nope"], "'nope' is not one of 'samples', 'failure-modes'"),
        (["--suite", "failure-modes", "--seeds", "0"], "--seeds must be 1"),
    ):
        result = CliRunner().invoke(app, ["synth", *args, "-o", str(tmp_path / "out")])
        assert result.exit_code == 2 and words in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
