"""`topgrasp eval --compare A B`: what changed between two reports, and its errors."""

import copy
import json

import pytest
from typer.testing import CliRunner

from cli.main import app
from topgrasp.config import resolve
from topgrasp.eval.compare import SCAN_KEYS, compare
from topgrasp.eval.runner import SCORE_KEYS, run_eval

WORLD, BANANA = "world/seed_world.ply", "banana/seed_world_banana.ply"
# 10 cm gaps merge the samples' objects (their pinched footprints and their colours would
# part them again)
MERGING = ["cluster.tolerance=0.1", "cluster.footprint_split=false", "cluster.colour_split=false"]


@pytest.fixture(scope="module")
def merged_report(mixed):
    """The mixed folder with clusters so coarse that neighbouring objects merge."""
    return run_eval(mixed, resolve(None, MERGING))


def test_a_report_against_itself_changes_nothing(mixed_report):
    diff = compare(mixed_report, mixed_report)
    for deltas in (diff["overall"], *diff["per_category"].values()):
        assert all(d["delta"] == 0 for d in deltas.values()), deltas
    assert set(diff["per_category"]) == {"world", "banana"}
    assert diff["scans"] == diff["only_in_a"] == diff["only_in_b"] == []
    assert diff["new_failures"] == diff["fixed"] == [] and diff["config"] == {}
    assert diff["same_dataset"] and diff["timing"]["ratio"] == 1


def test_another_config_shows_its_key_and_the_score_changes(mixed_report, merged_report):
    diff = compare(mixed_report, merged_report)
    assert diff["config"] == {
        "cluster.tolerance": {"a": 0.015, "b": 0.1},
        "cluster.footprint_split": {"a": True, "b": False},
        "cluster.colour_split": {"a": True, "b": False},
    }
    for key in SCORE_KEYS:
        d = diff["overall"][key]
        assert (d["a"], d["b"]) == (mixed_report["summary"][key], merged_report["summary"][key])
        assert d["delta"] == pytest.approx(d["b"] - d["a"])
    assert diff["overall"]["f_measure"]["delta"] < -0.2  # merged objects: measured -0.29
    world = diff["per_category"]["world"]["f_measure"]
    assert world["a"] == mixed_report["summary"]["per_category"]["world"]["f_measure"]
    # both scans changed; the world scene's F fell most (0.73 -> 0.33), so it comes first
    assert [s["path"] for s in diff["scans"]] == [WORLD, BANANA]
    world_scan = diff["scans"][0]["changes"]
    assert set(world_scan) == set(SCAN_KEYS) and world_scan["f_measure"]["delta"] < -0.3
    assert diff["new_failures"] == diff["fixed"] == []  # the same two files fail in both


def test_scans_failures_and_data_sets_that_differ(mixed_report):
    after = copy.deepcopy(mixed_report)
    rows = {row["path"]: row for row in after["scans"]}
    fixed = {**rows[WORLD], "path": "cut.ply", "category": ""}  # now read, as if repaired
    broken = {"path": WORLD, "category": "world", "error": "stage 'table': no plane"}
    after["scans"] = [fixed, broken, rows["notes.pcd"]]  # and the banana scan is gone
    after["failures"] = [broken, rows["notes.pcd"]]
    after["dataset"] = "elsewhere"
    after["summary"]["per_category"] = {"": after["summary"]["per_category"]["world"]}
    diff = compare(mixed_report, after)
    assert diff["only_in_a"] == [BANANA] and diff["only_in_b"] == []
    assert diff["new_failures"] == [{"path": WORLD, "error": "stage 'table': no plane"}]
    assert [f["path"] for f in diff["fixed"]] == ["cut.ply"]
    assert "truncated" in diff["fixed"][0]["error"]
    assert diff["scans"] == []  # the one scan processed in both (none) could not change
    assert not diff["same_dataset"] and diff["datasets"]["b"] == "elsewhere"
    # categories of one report only: the other side is None, and so is the change
    assert diff["per_category"]["banana"]["f_measure"]["b"] is None
    assert diff["per_category"][""]["f_measure"]["a"] is None
    assert diff["per_category"]["banana"]["f_measure"]["delta"] is None


@pytest.fixture
def report_files(tmp_path, mixed_report, merged_report):
    paths = []
    for name, doc in (("a", mixed_report), ("b", merged_report)):
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(doc))
        paths.append(path)
    return paths


def test_cli_compare_spells_config_values_as_yaml(tmp_path, mixed_report):
    # issue 11: an option left at null printed as Python's None
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(mixed_report))
    config = {
        **mixed_report["config"],
        "robot": {**mixed_report["config"]["robot"], "sensor_to_robot": [[1, 0], [0, 1]]},
    }
    b.write_text(json.dumps({**mixed_report, "config": config}))
    out = (
        CliRunner()
        .invoke(app, ["eval", "--compare", str(a), str(b)], env={"COLUMNS": "200"})
        .stdout
    )
    assert "robot.sensor_to_robot null → [[1, 0], [0, 1]]" in out and "None" not in out


def test_cli_compare_prints_the_changes(report_files):
    a, b = report_files
    result = CliRunner().invoke(app, ["eval", "--compare", str(a), str(b)])
    assert result.exit_code == 0, result.stderr
    out = result.stdout
    assert f"A = {a}" in out and f"B = {b}" in out
    assert "configs differ: cluster.colour_split true → false" in out
    assert "cluster.footprint_split true → false" in out
    assert "cluster.tolerance 0.015 → 0.1" in out
    assert "f_measure" in out and "grasp_validity" in out
    assert out.index(WORLD) < out.index("banana/")  # largest change first (paths may wrap)
    assert "median time per scan" in out and result.stderr == ""
    same = CliRunner().invoke(app, ["eval", "--compare", str(a), str(a)])
    assert same.exit_code == 0 and "configs differ" not in same.stdout
    assert "no scan's F-measure, grasp coverage, validity or grasp count changed" in same.stdout


def _broken(doc):
    doc = copy.deepcopy(doc)
    next(r for r in doc["scans"] if "scores" in r)["scores"]["f_measure"] = 1.5
    return json.dumps(doc)


@pytest.mark.parametrize(
    "content, words",
    [
        (None, ["no such file"]),
        ('{"schema": ', ["not valid JSON"]),
        ('{"schema": "topgrasp.grasps", "version": 1}', ["not a topgrasp.eval_report document"]),
        ('{"schema": "topgrasp.eval_report", "version": 7}', ["version 7"]),
        (_broken, ["not a valid topgrasp.eval_report document", "f_measure", "1.5"]),
    ],
    ids=["missing", "not json", "grasps document", "newer version", "score above 1"],
)
def test_cli_compare_a_bad_file_is_one_line_naming_it(report_files, mixed_report, content, words):
    a, b = report_files
    if content is None:
        b.unlink()
    else:
        b.write_text(content(mixed_report) if callable(content) else content)
    result = CliRunner().invoke(app, ["eval", "--compare", str(a), str(b)])
    assert result.exit_code == 1 and result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"topgrasp: {b}: "), result.stderr
    assert all(w in lines[0] for w in words), lines[0]


def test_cli_eval_wants_a_data_set_or_compare_not_both(mixed, report_files):
    a, b = report_files
    runner = CliRunner()
    neither = runner.invoke(app, ["eval"])
    assert neither.exit_code == 2 and "DATASET" in neither.stderr and "--compare" in neither.stderr
    both = runner.invoke(app, ["eval", str(mixed), "--compare", str(a), str(b)])
    assert both.exit_code == 2 and "not both" in both.stderr
    one = runner.invoke(app, ["eval", "--compare", str(a)])
    assert one.exit_code == 2 and "--compare" in one.stderr
