"""`topgrasp eval` over a folder: scores, failures recorded, bars, parallel == serial."""

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cli.main import app
from topgrasp.config import resolve
from topgrasp.eval.runner import run_eval

SAMPLES = Path(__file__).resolve().parents[2] / "data" / "samples"


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    """Two labelled scans in two categories, a truncated PLY and a file that is no cloud."""
    root = tmp_path_factory.mktemp("mixed")
    for category, name in (("world", "seed_world.ply"), ("banana", "seed_world_banana.ply")):
        (root / category).mkdir()
        shutil.copy(SAMPLES / name, root / category / name)
    data = (SAMPLES / "seed_world.ply").read_bytes()
    (root / "cut.ply").write_bytes(data[: len(data) // 2])
    (root / "notes.pcd").write_text("not a point cloud\n")
    return root


def test_mixed_folder_completes_and_lists_the_failures(mixed, tmp_path):
    result = CliRunner().invoke(app, ["eval", str(mixed), "-o", str(tmp_path)])
    assert result.exit_code == 1, result.stderr  # some scans failed
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["schema"] == "topgrasp.eval_report"
    assert report["n_scans"] == 4 and report["n_scored"] == 2
    assert sorted(f["path"] for f in report["failures"]) == ["cut.ply", "notes.pcd"]
    assert all("truncated" in f["error"] or "not a PCD" in f["error"]
               for f in report["failures"])
    summary = report["summary"]
    assert set(summary["per_category"]) == {"world", "banana"}
    assert summary["f_measure"] > 0.8  # measured 0.86: low rims and bases stay with the table
    md = (tmp_path / "report.md").read_text()
    assert "## Failures" in md and "cut.ply" in md and "## Per category" in md


def test_fail_under_turns_a_low_score_into_exit_4(mixed, tmp_path):
    runner = CliRunner()
    high = runner.invoke(app, ["eval", str(mixed), "-o", str(tmp_path), "--fail-under",
                               "f_measure=1.01"])
    assert high.exit_code == 4 and "below the bar: f_measure" in high.stderr
    bad = runner.invoke(app, ["eval", str(mixed), "-o", str(tmp_path), "--fail-under",
                              "accuracy=0.5"])
    assert bad.exit_code == 2 and "--fail-under 'accuracy=0.5'" in bad.stderr


def test_two_workers_give_the_same_scores_as_one(mixed):
    cfg = resolve()
    serial, parallel = run_eval(mixed, cfg, workers=1), run_eval(mixed, cfg, workers=2)
    assert _untimed(serial["scans"]) == _untimed(parallel["scans"])
    assert serial["summary"] == parallel["summary"]


def test_a_local_dask_cluster_gives_the_same_scores_as_one_process(mixed, tmp_path):
    distributed = pytest.importorskip("distributed")
    cfg = resolve()
    serial = run_eval(mixed, cfg, workers=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        on_dask = run_eval(mixed, cfg, executor="dask", scheduler=cluster.scheduler_address)
        result = CliRunner().invoke(app, ["eval", str(mixed), "-o", str(tmp_path),
                                          "--executor", "dask", "--scheduler",
                                          cluster.scheduler_address])
    assert _untimed(serial["scans"]) == _untimed(on_dask["scans"])
    assert serial["summary"] == on_dask["summary"]
    assert result.exit_code == 1, result.stderr  # the two bad files, as in the serial run
    assert _untimed(json.loads((tmp_path / "report.json").read_text())["scans"]) == \
        _untimed(serial["scans"])


def test_executor_options_are_checked_before_anything_runs(mixed, tmp_path, monkeypatch):
    monkeypatch.setattr("topgrasp.eval.runner.DASK_CONNECT_SECONDS", 1)
    runner = CliRunner()
    out = tmp_path / "out"
    lone = runner.invoke(app, ["eval", str(mixed), "-o", str(out), "--executor", "dask"])
    assert lone.exit_code == 2 and "--scheduler" in lone.stderr
    odd = runner.invoke(app, ["eval", str(mixed), "-o", str(out), "--executor", "ray"])
    assert odd.exit_code == 2 and "--executor 'ray'" in odd.stderr
    nobody = runner.invoke(app, ["eval", str(mixed), "-o", str(out), "--executor", "dask",
                                 "--scheduler", "tcp://127.0.0.1:9"])
    assert nobody.exit_code == 1 and "--scheduler tcp://127.0.0.1:9" in nobody.stderr
    assert len(nobody.stderr.strip().splitlines()) == 1
    assert not (out / "report.json").exists()


def _untimed(rows):
    return [{k: v for k, v in r.items() if k not in ("seconds", "stages")} for r in rows]
