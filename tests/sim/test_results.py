"""`topgrasp sim` and `eval --simulate`: the grasps of a scan tried on its ground truth,
in documents that follow their schemas, with one-line errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import jsonschema
import pytest
from typer.testing import CliRunner

pytest.importorskip("mujoco")

from cli.main import app  # noqa: E402
from topgrasp.errors import InputError  # noqa: E402
from topgrasp.io.results import read_document, schema  # noqa: E402
from topgrasp.sim.results import sidecar_path  # noqa: E402
from topgrasp.sim.scene import Truth  # noqa: E402

SAMPLES = Path(__file__).resolve().parents[2] / "data" / "samples"


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args], env={"COLUMNS": "200"})


@pytest.fixture(scope="module")
def clutter(tmp_path_factory):
    """The clutter sample (13 objects) and its grasps JSON, side by side in a folder."""
    folder = tmp_path_factory.mktemp("clutter")
    for name in ("clutter.ply", "clutter.gt.json"):
        shutil.copy(SAMPLES / name, folder / name)
    result = folder / "clutter.json"
    assert invoke("detect", folder / "clutter.ply", "-o", result).exit_code == 0
    return folder, result


@pytest.fixture(scope="module")
def simulated(clutter):
    folder, result = clutter
    run = invoke("sim", result)
    assert run.exit_code == 0, run.output
    return run, json.loads((folder / "clutter.sim.json").read_text())


def test_every_grasp_is_tried_on_the_object_it_takes(clutter, simulated):
    _, result = clutter
    _, doc = simulated
    jsonschema.validate(doc, schema("sim"))
    grasps = read_document(result)
    assert len(doc["grasps"]) == sum(len(o["grasps"]) for o in grasps["objects"])
    truth = json.loads((SAMPLES / "clutter.gt.json").read_text())
    names = {o["name"]: o["type"] for o in truth["objects"]}
    for row in doc["grasps"]:
        assert names[row["truth"]] == row["kind"]
    # one object per detected object: its grasps all take the same ground-truth object
    owners = {}
    for row in doc["grasps"]:
        owners.setdefault(row["object"], set()).add(row["truth"])
    assert all(len(found) == 1 for found in owners.values())
    assert len({next(iter(v)) for v in owners.values()}) == len(owners)


def test_the_summary_counts_the_rows(simulated):
    _, doc = simulated
    rows, summary = doc["grasps"], doc["summary"]
    assert summary["all"]["n"] == len(rows)
    assert summary["all"]["held"] == sum(r["held"] for r in rows)
    assert summary["top1"]["n"] == sum(r["rank"] == 0 for r in rows)
    assert sum(summary["reasons"].values()) == sum(not r["held"] for r in rows)
    assert sum(k["all"]["n"] for k in summary["kinds"].values()) == len(rows)
    for row in rows:
        assert (row["reason"] is None) == row["held"]


def test_boxes_and_cylinders_hold(simulated):
    # the kinds whose grasps are plain: two flat or round faces, well inside the opening
    _, doc = simulated
    for kind in ("box", "cylinder"):
        assert doc["summary"]["kinds"][kind]["top1"]["success"] == 1.0


def test_the_table_names_each_grasp_and_the_totals(simulated):
    run, doc = simulated
    assert "held: top-1" in run.output
    assert f"all grasps {doc['summary']['all']['held']}/{doc['summary']['all']['n']}" in run.output


def test_a_scan_without_ground_truth_is_one_line_naming_truth(clutter, tmp_path):
    _, result = clutter
    moved = tmp_path / "alone.json"
    shutil.copy(result, moved)
    doc = json.loads(moved.read_text())
    doc["input"]["path"] = str(tmp_path / "gone.ply")
    moved.write_text(json.dumps(doc))
    run = invoke("sim", moved)
    assert run.exit_code == 1
    line = run.output.strip()
    assert line.startswith("topgrasp: ") and "--truth" in line and "\n" not in line
    assert not (tmp_path / "alone.sim.json").exists()


def test_a_sidecar_without_objects_or_camera_is_refused(tmp_path):
    with pytest.raises(InputError, match="x.gt.json: not a ground-truth sidecar"):
        Truth({"objects": []}, "x.gt.json")


def test_the_sidecar_is_found_beside_the_scan(clutter):
    folder, result = clutter
    assert sidecar_path(read_document(result), result) == folder / "clutter.gt.json"


def test_eval_simulate_adds_the_physics_check(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    for name in ("seed_world.ply", "seed_world.gt.json"):
        shutil.copy(SAMPLES / name, data / name)
    run = invoke("eval", data, "--simulate", "-o", tmp_path / "out")
    assert run.exit_code == 0, run.output
    report = read_document(tmp_path / "out" / "report.json", "eval_report")
    row = report["scans"][0]
    sim = {
        "schema": "topgrasp.sim",
        "version": 1,
        "generator": "",
        "input": "",
        "ground_truth": "",
        "gripper": {},
        "sim": {},
        **row["sim"],
    }
    jsonschema.validate(sim, schema("sim"))
    assert report["sim"]["summary"]["all"]["n"] == row["n_grasps"]
    assert "## Physics check" in (tmp_path / "out" / "report.md").read_text()
    assert (tmp_path / "out" / "sim.png").stat().st_size > 0
    assert "grasps tried in the simulator" in run.output


@pytest.fixture
def no_mujoco(monkeypatch):
    import builtins

    real = builtins.__import__

    def refuse(name, *args, **kwargs):
        if name == "mujoco":
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", refuse)


def test_sim_without_mujoco_is_a_usage_error(clutter, tmp_path, no_mujoco):
    _, result = clutter
    run = invoke("sim", result, "-o", tmp_path / "s.json")
    assert run.exit_code == 2
    assert run.output.strip() == (
        "topgrasp: the physics check needs MuJoCo: pip install 'topgrasp[sim]'"
    )
    assert not (tmp_path / "s.json").exists()


def test_eval_simulate_without_mujoco_is_refused_before_running(tmp_path, no_mujoco):
    run = invoke("eval", SAMPLES, "--simulate", "-o", tmp_path / "out")
    assert run.exit_code == 2
    assert "--simulate: the physics check needs MuJoCo: pip install 'topgrasp[sim]'" in run.output
    assert not (tmp_path / "out").exists()
