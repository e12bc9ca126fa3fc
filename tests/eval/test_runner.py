"""`topgrasp eval` over a folder: scores, failures recorded, outputs, bars, parallel ==
serial."""

import json
import re
import shutil

import jsonschema
import pytest
from typer.testing import CliRunner

from cli.main import app
from tests.eval.conftest import SAMPLES
from topgrasp.config import resolve
from topgrasp.eval.runner import run_eval
from topgrasp.io.results import schema


def test_mixed_folder_completes_and_lists_the_failures(mixed, tmp_path):
    result = CliRunner().invoke(app, ["eval", str(mixed), "-o", str(tmp_path)])
    assert result.exit_code == 1, result.stderr  # some scans failed
    report = json.loads((tmp_path / "report.json").read_text())
    jsonschema.Draft202012Validator(schema("eval_report")).validate(report)
    assert report["n_scans"] == 4 and report["n_scored"] == 2
    assert sorted(f["path"] for f in report["failures"]) == ["cut.ply", "notes.pcd"]
    assert all("truncated" in f["error"] or "not a PCD" in f["error"] for f in report["failures"])
    summary = report["summary"]
    assert set(summary["per_category"]) == {"world", "banana"}
    assert summary["f_measure"] > 0.95  # measured 0.99 (0.86 before the bowls' floors were theirs)
    md = (tmp_path / "report.md").read_text()
    assert "## Failures" in md and "cut.ply" in md and "## Per category" in md
    assert "## Time per stage" in md and "| table | 2 |" in md
    figures = ("scores.png", "categories.png", "stages.png")
    assert all((tmp_path / name).is_file() and f"]({name})" in md for name in figures)
    # the terminal: a row per category and the total, then what was written
    for category in ("world", "banana"):
        assert re.search(rf"^\s*{category}\s+1\s+\d\.\d{{3}}\s", result.stdout, re.MULTILINE)
    assert re.search(r"^\s*all\s+2\s+0\.9\d\d\s", result.stdout, re.MULTILINE)  # F first
    assert f"wrote {tmp_path / 'report.json'}, report.md, " + ", ".join(figures) in result.stdout
    assert "failed: cut.ply" in result.stderr and "failed:" not in result.stdout


def test_fail_under_turns_a_low_score_into_exit_4(mixed, tmp_path):
    runner = CliRunner()
    high = runner.invoke(
        app, ["eval", str(mixed), "-o", str(tmp_path), "--fail-under", "f_measure=1.01"]
    )
    assert high.exit_code == 4 and "below the bar: f_measure" in high.stderr
    bad = runner.invoke(
        app, ["eval", str(mixed), "-o", str(tmp_path), "--fail-under", "accuracy=0.5"]
    )
    assert bad.exit_code == 2 and "--fail-under 'accuracy=0.5'" in bad.stderr


def test_two_workers_give_the_same_scores_as_one(mixed, mixed_report):
    serial, parallel = mixed_report, run_eval(mixed, resolve(), workers=2)
    assert _untimed(serial["scans"]) == _untimed(parallel["scans"])
    assert serial["summary"] == parallel["summary"]


def test_a_local_dask_cluster_gives_the_same_scores_as_one_process(mixed, mixed_report, tmp_path):
    distributed = pytest.importorskip("distributed")
    cfg, serial = resolve(), mixed_report
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        on_dask = run_eval(mixed, cfg, executor="dask", scheduler=cluster.scheduler_address)
        result = CliRunner().invoke(
            app,
            [
                "eval",
                str(mixed),
                "-o",
                str(tmp_path),
                "--executor",
                "dask",
                "--scheduler",
                cluster.scheduler_address,
            ],
        )
    assert _untimed(serial["scans"]) == _untimed(on_dask["scans"])
    assert serial["summary"] == on_dask["summary"]
    assert result.exit_code == 1, result.stderr  # the two bad files, as in the serial run
    assert _untimed(json.loads((tmp_path / "report.json").read_text())["scans"]) == _untimed(
        serial["scans"]
    )


def test_executor_options_are_checked_before_anything_runs(mixed, tmp_path, monkeypatch):
    monkeypatch.setattr("topgrasp.eval.runner.DASK_CONNECT_SECONDS", 1)
    runner = CliRunner()
    out = tmp_path / "out"
    lone = runner.invoke(app, ["eval", str(mixed), "-o", str(out), "--executor", "dask"])
    assert lone.exit_code == 2 and "--scheduler" in lone.stderr
    odd = runner.invoke(app, ["eval", str(mixed), "-o", str(out), "--executor", "ray"])
    assert odd.exit_code == 2 and "'--executor': 'ray' is not one of" in odd.stderr
    nobody = runner.invoke(
        app,
        [
            "eval",
            str(mixed),
            "-o",
            str(out),
            "--executor",
            "dask",
            "--scheduler",
            "tcp://127.0.0.1:9",
        ],
    )
    assert nobody.exit_code == 1 and "--scheduler tcp://127.0.0.1:9" in nobody.stderr
    assert len(nobody.stderr.strip().splitlines()) == 1
    assert not (out / "report.json").exists()


def _untimed(rows):
    return [{k: v for k, v in r.items() if k not in ("seconds", "stages")} for r in rows]


def test_a_scan_in_millimetres_scores_as_in_metres(tmp_path):
    """load.scale: ground truth and grasps are compared in metres, as the pipeline works."""
    from dataclasses import replace

    from topgrasp.io.clouds import read_cloud, write_cloud

    cloud = read_cloud(SAMPLES / "seed_world.ply").cloud
    (tmp_path / "m").mkdir()
    (tmp_path / "mm").mkdir()
    shutil.copy(SAMPLES / "seed_world.ply", tmp_path / "m" / "scan.ply")
    write_cloud(tmp_path / "mm" / "scan.ply", replace(cloud, points=cloud.points * 1000.0))
    metres = run_eval(tmp_path / "m", resolve())["scans"][0]["scores"]
    millimetres = run_eval(tmp_path / "mm", resolve(None, ["load.scale=0.001"]))
    assert millimetres["scans"][0]["scores"] == pytest.approx(metres, abs=1e-9)


def test_grasps_are_scored_per_object_with_its_parts_together(tmp_path):
    """mOSD gives an object's parts (a tin, its lid) labels within one decade: segments for
    the segmentation scores, but one object to grasp."""
    from dataclasses import replace

    import numpy as np

    from topgrasp.io.clouds import read_cloud, write_cloud

    cloud = read_cloud(SAMPLES / "seed_world.ply").cloud
    labels = cloud.labels.copy()
    first = labels == 20
    lid = first & (cloud.points[:, 1] < np.median(cloud.points[first, 1]))  # half of it
    labels[lid] = 21
    for name, scan in (("whole", cloud), ("parts", replace(cloud, labels=labels))):
        (tmp_path / name).mkdir()
        write_cloud(tmp_path / name / "scan.ply", scan)
    whole = run_eval(tmp_path / "whole", resolve())["scans"][0]["scores"]
    parts = run_eval(tmp_path / "parts", resolve())["scans"][0]["scores"]
    assert (whole["n_gt"], parts["n_gt"]) == (3, 4)
    assert whole["n_gt_objects"] == parts["n_gt_objects"] == 3
    assert parts["f_measure"] < whole["f_measure"]  # the pipeline keeps the object whole
    assert parts["grasp_coverage"] == whole["grasp_coverage"]
    assert parts["grasp_validity"] == whole["grasp_validity"]


def test_an_output_that_cannot_be_a_folder_is_refused_before_anything_runs(mixed, tmp_path):
    runner = CliRunner()
    afile = tmp_path / "report.txt"
    afile.write_text("the user's")
    for out, words in (
        (afile, "is a file; eval writes a folder"),
        (afile / "sub", "is a file, not a directory"),
    ):
        result = runner.invoke(app, ["eval", str(mixed), "-o", str(out)])
        assert result.exit_code == 2 and words in result.stderr, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
    assert afile.read_text() == "the user's"


def test_a_failed_run_leaves_no_output_folder(tmp_path):
    result = CliRunner().invoke(
        app, ["eval", str(tmp_path / "nowhere"), "-o", str(tmp_path / "out")]
    )
    assert result.exit_code == 1 and "not a directory of scans" in result.stderr
    assert not (tmp_path / "out").exists()


def test_boundaries_are_scored_on_organized_scans_only(tmp_path):
    from dataclasses import replace

    from topgrasp.io.clouds import read_cloud, write_cloud

    cloud = read_cloud(SAMPLES / "seed_world.ply").cloud
    (tmp_path / "grid").mkdir()
    (tmp_path / "list").mkdir()
    shutil.copy(SAMPLES / "seed_world.ply", tmp_path / "grid" / "scan.ply")
    write_cloud(tmp_path / "list" / "scan.ply", replace(cloud, width=len(cloud), height=1))
    report = run_eval(tmp_path, resolve())
    grid, listed = (r["scores"] for r in report["scans"])
    assert 0.5 < grid["boundary_f_measure"] <= 1.0
    assert "boundary_f_measure" not in listed
    assert listed["f_measure"] == pytest.approx(grid["f_measure"])  # the same points
    assert report["summary"]["boundary_f_measure"] == grid["boundary_f_measure"]
    jsonschema.validate(report, schema("eval_report"))


def test_a_grid_listing_only_its_valid_points_is_scored_by_file_row(tmp_path):
    """A PLY with an `index` column (a 448 x 252 grid, its NaN points left out) names its
    points by grid row; the scores and the boundary image must use those rows."""
    scan = SAMPLES / "grasp_labels" / "scene_00.ply"
    shutil.copy(scan, tmp_path / "scan.ply")
    # The learning scans keep only the table within 1.5 cm of each object: no table in view
    # but two plates, 1 to 2 cm above it; the report's largest plane takes the plates.
    row = run_eval(tmp_path, resolve(None, ["table.planes=1"]))["scans"][0]
    assert "error" not in row, row
    assert row["scores"]["n_gt"] == 8 and 0 < row["scores"]["f_measure"] <= 1
    assert "boundary_f_measure" in row["scores"]


def test_a_bug_on_one_scan_is_recorded_and_the_others_are_scored(mixed, monkeypatch):
    import topgrasp.eval.runner as runner

    def broken(scene, original, config, sidecar):
        if "banana" in scene.source.path:
            raise ZeroDivisionError("division by zero")
        return real(scene, original, config, sidecar)

    real = runner._scores
    monkeypatch.setattr(runner, "_scores", broken)
    report = run_eval(mixed, resolve())
    failed = {f["path"]: f["error"] for f in report["failures"]}
    assert failed["banana/seed_world_banana.ply"].startswith(
        "internal error: ZeroDivisionError: division by zero (topgrasp detect "
    )
    assert report["n_scored"] == 1 and len(failed) == 3


def test_workers_with_another_topgrasp_are_refused():
    """Before any scan is sent; one line naming the scheduler and the odd workers."""
    import topgrasp
    from topgrasp.errors import ConfigError
    from topgrasp.eval.runner import check_worker_versions

    class Client:
        def __init__(self, versions):
            self.versions = versions

        def run(self, probe, on_error):
            assert on_error == "return"
            here = probe()  # the probe itself runs, as a worker would run it
            return {a: here if v is None else v for a, v in self.versions.items()}

    check_worker_versions(Client({"tcp://a:1": None, "tcp://b:1": None}), "tcp://s:1")
    with pytest.raises(ConfigError) as e:
        check_worker_versions(
            Client(
                {"tcp://a:1": None, "tcp://b:1": "0.0.9", "tcp://c:1": ImportError("no module")}
            ),
            "tcp://s:1",
        )
    message = str(e.value)  # the library names its parameter; the CLI, its flag
    assert "\n" not in message and message.startswith("scheduler tcp://s:1: 2 of 3 workers")
    assert str(e.value.named({"scheduler": "--scheduler"})).startswith("--scheduler tcp://s:1:")
    assert f"not run topgrasp {topgrasp.__version__}" in message
    assert "tcp://b:1 has 0.0.9" in message and "tcp://c:1 has no topgrasp" in message


def test_near_any_measures_as_the_tree_and_includes_the_radius():
    import numpy as np

    from topgrasp.eval.runner import _near_any

    # binary fractions: every distance is exact
    points = np.array([[0.5, 0.0, 0.0], [3.0, 4.0, 0.0], [np.nan, 0.0, 0.0]])
    centre = np.zeros(3)
    assert _near_any(points, centre, 0.5)  # exactly at the radius counts
    assert not _near_any(points, centre, 0.25)
    assert _near_any(points[1:], centre, 5.0) and not _near_any(points[1:], centre, 4.75)
    assert not _near_any(points[:0], centre, 1.0)
