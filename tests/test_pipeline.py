"""The pipeline end to end: stage by stage equals `detect`, determinism, no mutation.

Running `topgrasp stage NAME` for every stage in turn, each on the file the previous one
wrote, and then `topgrasp stage write`, must give exactly the document `topgrasp detect`
writes for the same input and config (everything but the timings).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import plyfile
import pytest
from typer.testing import CliRunner

from cli.main import app
from topgrasp.config import resolve
from topgrasp.errors import InputError, StageError
from topgrasp.io.clouds import read_cloud, write_cloud
from topgrasp.io.scene_file import raw_scene
from topgrasp.model import Cloud
from topgrasp.pipeline import PIPELINE, Context, run_stages, stages_after

ROOT = Path(__file__).resolve().parents[1]
SEED_WORLD = ROOT / "data" / "samples" / "seed_world.ply"
CONFIGS = {"default": None, "seed-pcl": ROOT / "configs" / "seed-pcl.yaml"}


def cli(*args):
    return CliRunner().invoke(app, [str(a) for a in args], env={"COLUMNS": "200"})


def config_args(config: Path | None) -> list:
    return [] if config is None else ["-c", config]


def without_timings(doc: dict) -> dict:
    return {k: v for k, v in doc.items() if k not in ("timings", "total_seconds")}


def run_stage_by_stage(scene: Path, folder: Path, config: Path | None):
    """Every stage in turn through the CLI; returns (stage files, final JSON, write's result)."""
    files, previous = {}, scene
    for name in PIPELINE:
        files[name] = folder / f"{len(files):02d}_{name}.ply"
        result = cli("stage", name, previous, "-o", files[name], *config_args(config))
        assert result.exit_code == 0, (name, result.stderr)
        assert result.stderr == ""
        previous = files[name]
    out = folder / "out.json"
    result = cli("stage", "write", previous, "-o", out, *config_args(config))
    return files, out, result


@pytest.fixture(scope="module", params=list(CONFIGS))
def both_ways(request, tmp_path_factory):
    """seed_world.ply through `detect` and through the stages one by one, with one config."""
    config = CONFIGS[request.param]
    folder = tmp_path_factory.mktemp(f"sbs-{request.param}")
    detected = folder / "detect.json"
    det = cli("detect", SEED_WORLD, "-o", detected, "-q", *config_args(config))
    assert det.exit_code == 0, det.stderr
    files, out, write = run_stage_by_stage(SEED_WORLD, folder, config)
    return {
        "config": config,
        "detect": json.loads(detected.read_text()),
        "detect_path": detected,
        "stages": json.loads(out.read_text()),
        "write": write,
        "files": files,
        "out": out,
        "detect_result": det,
    }


# ----------------------------------------------------------------------------- stage by stage


def test_stage_by_stage_equals_detect(both_ways):
    staged, detected = both_ways["stages"], both_ways["detect"]
    assert both_ways["write"].exit_code == both_ways["detect_result"].exit_code == 0
    assert staged["objects"] and any(o["grasps"] for o in staged["objects"])
    # The parts that matter, compared exactly (floats bit for bit, through JSON).
    assert staged["table"] == detected["table"]
    assert staged["objects"] == detected["objects"]
    assert [o["grasps"] for o in staged["objects"]] == [o["grasps"] for o in detected["objects"]]
    assert staged["config"] == detected["config"]
    assert staged["input"] == detected["input"]
    # ... and everything else too, except how long it took.
    assert without_timings(staged) == without_timings(detected)
    assert [t["stage"] for t in staged["timings"]] == [t["stage"] for t in detected["timings"]]


def test_stage_write_also_writes_the_report(both_ways):
    out = both_ways["out"]
    report = out.with_suffix(".md")
    assert report.is_file()
    assert (
        report.read_text().splitlines()[:4]
        == both_ways["detect_path"].with_suffix(".md").read_text().splitlines()[:4]
    )


def test_stage_files_are_ordinary_ply(both_ways):
    files, doc = both_ways["files"], both_ways["stages"]
    for name, path in files.items():
        loaded = read_cloud(path)
        assert {"object", "top", "table"} <= set(loaded.columns), name
        assert np.isfinite(loaded.cloud.points).all() or name == "load"
    # A plain PLY reader sees the per-point labels too.
    ply = plyfile.PlyData.read(str(files["quality"]))
    names = [p.name for p in ply["vertex"].properties]
    assert names[:3] == ["x", "y", "z"] and {"object", "top", "table"} <= set(names)
    last = read_cloud(files["quality"]).columns
    assert int(last["table"].sum()) == doc["table"]["n_inliers"]
    assert sorted(set(last["object"].tolist()) - {-1}) == [o["id"] for o in doc["objects"]]
    for obj in doc["objects"]:
        assert int((last["object"] == obj["id"]).sum()) == obj["n_points"]
    assert int(last["top"].sum()) == sum(o["top_surface"]["n_inliers"] for o in doc["objects"])


def test_stage_hull_without_top_surface_exits_1(both_ways, tmp_path):
    out = tmp_path / "hull.ply"
    for source in (both_ways["files"]["load"], both_ways["files"]["cluster"], SEED_WORLD):
        result = cli("stage", "hull", source, "-o", out)
        assert result.exit_code == 1
        lines = result.stderr.splitlines()
        assert len(lines) == 1 and "Traceback" not in result.output
        assert lines[0] == (
            "topgrasp: stage 'hull': needs 'top_surfaces', which stage "
            "'top_surface' provides; run that first"
        )
        assert not out.exists()


@pytest.mark.parametrize(
    "name, source, last",
    [
        ("load", "cluster", "cluster"),
        ("grasp", "quality", "quality"),
        ("downsample", "table", "table"),
        ("table", "table", "table"),
    ],
)
def test_stage_out_of_order_or_again_exits_1(both_ways, tmp_path, name, source, last):
    # Re-running a stage, or an earlier one, on a later stage file would leave stale results
    # (e.g. grasp again after quality dropped every metric, downsample after table renumbered
    # the rows the table's inliers point at).
    out = tmp_path / "again.ply"
    result = cli("stage", name, both_ways["files"][source], "-o", out)
    assert result.exit_code == 1, result.stdout
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"topgrasp: stage '{name}': ")
    assert f"been through '{last}' already" in line
    assert not out.exists()


def test_stage_on_a_raw_scan_loads_it_first(tmp_path):
    # `stage NAME RAW.ply` runs load, then NAME.
    out = tmp_path / "crop.ply"
    result = cli("stage", "crop", SEED_WORLD, "-o", out)
    assert result.exit_code == 0, result.stderr
    assert result.stdout.strip() == f"crop: ok; wrote {out}"


def _status_cloud(path: Path, z_shift: float) -> Path:
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.3, 0.3, (20000, 2))
    points = np.c_[xy, 0.8 + z_shift + 0.001 * rng.standard_normal(20000)]
    write_cloud(path, Cloud(points=points, index=np.arange(len(points))))
    return path


@pytest.mark.parametrize("z_shift, status", [(0.0, "no_objects"), (5.0, "no_points")])
def test_failed_scene_stage_by_stage_equals_detect(tmp_path, z_shift, status):
    # A bare table (cluster finds nothing) and a plane beyond the crop range: the later
    # stages pass the scene through, as in detect, and both end with the same document.
    scene = _status_cloud(tmp_path / "plane.ply", z_shift)
    det = cli("detect", scene, "-o", tmp_path / "det.json", "-q")
    assert det.exit_code == 3
    _, out, write = run_stage_by_stage(scene, tmp_path, None)
    assert write.exit_code == 3
    staged = json.loads(out.read_text())
    assert staged["status"].startswith(status)
    assert without_timings(staged) == without_timings(
        json.loads((tmp_path / "det.json").read_text())
    )


# ----------------------------------------------------------------------------- determinism


def test_detect_twice_gives_identical_json(both_ways, tmp_path):
    again = tmp_path / "again.json"
    result = cli("detect", SEED_WORLD, "-o", again, "-q", *config_args(both_ways["config"]))
    assert result.exit_code == 0
    assert without_timings(json.loads(again.read_text())) == without_timings(both_ways["detect"])


def test_seed_is_recorded_in_the_document(both_ways, tmp_path):
    out = tmp_path / "seed7.json"
    result = cli(
        "detect", SEED_WORLD, "-o", out, "-q", "--set", "seed=7", *config_args(both_ways["config"])
    )
    assert result.exit_code in (0, 3)
    doc = json.loads(out.read_text())
    assert doc["config"]["seed"] == 7
    assert {k: v for k, v in doc["config"].items() if k != "seed"} == {
        k: v for k, v in both_ways["detect"]["config"].items() if k != "seed"
    }


def _fingerprint(value):
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__name__,) + tuple(
            (f.name, _fingerprint(getattr(value, f.name))) for f in dataclasses.fields(value)
        )
    if isinstance(value, (tuple, list)):
        return tuple(_fingerprint(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((k, _fingerprint(v)) for k, v in value.items()))
    if hasattr(value, "wkb"):
        return ("geometry", value.wkb)
    return value


def test_pipeline_does_not_mutate_its_input_scene():
    ctx = Context(resolve())
    loaded = run_stages(raw_scene(SEED_WORLD), ["load"], ctx)
    before = _fingerprint(loaded)
    done = run_stages(loaded, stages_after("load"), ctx)
    assert _fingerprint(loaded) == before
    assert done.status == "ok" and done is not loaded
    assert loaded.table is None and loaded.objects is None and loaded.stages_run == ("load",)


def test_requirements_are_checked_before_any_point_is_read():
    ctx = Context(resolve())
    # The file does not exist: an InputError would mean it was opened first.
    with pytest.raises(StageError, match="stage 'hull': needs 'top_surfaces'"):
        run_stages(raw_scene("/nonexistent/scan.ply"), ["load", "crop", "hull"], ctx)
    with pytest.raises(InputError):
        run_stages(raw_scene("/nonexistent/scan.ply"), ["load"], ctx)


def test_filled_puts_each_point_at_its_file_row():
    from topgrasp.model import Cloud

    cloud = Cloud(
        points=np.array([[1.0, 2, 3], [4, 5, 6]]),
        index=np.array([3, 1]),
        labels=np.array([20, 30]),
        width=3,
        height=2,
    )
    full = cloud.filled()
    assert len(full) == 6 and full.index.tolist() == list(range(6))
    assert full.points[3].tolist() == [1, 2, 3] and full.points[1].tolist() == [4, 5, 6]
    assert np.isnan(full.points[[0, 2, 4, 5]]).all()
    assert full.labels.tolist() == [0, 30, 0, 20, 0, 0] and full.colors is None
    whole = Cloud(points=np.zeros((6, 3)), index=np.arange(6), width=3, height=2)
    assert whole.filled() is whole
