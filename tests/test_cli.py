"""The `topgrasp` command line: exit codes, one-line errors, files written and not written.

The rules (issue 2): bad input gets ONE line on stderr starting with "topgrasp: " that names
the file, stage or key; a documented exit code (0 ok, 1 input or processing failure,
2 usage/config, 3 processed but some scene got no grasp); no traceback; and no output file
left behind: an existing output file survives a failed run byte for byte.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from cli.main import app
from tests.clouds import cut, plane_cloud, small_cloud
from topgrasp import __version__
from topgrasp.io.clouds import write_cloud, write_pcd
from topgrasp.io.results import schema
from topgrasp.model import Cloud
from topgrasp.registry import STAGES
from topgrasp.stages.write import report_path

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "data" / "samples"
CONFIGS = ROOT / "configs"
SEED_WORLD = SAMPLES / "seed_world.ply"
OBLIQUE = SAMPLES / "seed_world_oblique.ply"
PRECIOUS = b"what the user had before the run\n"


# ----------------------------------------------------------------------------- helpers


def cli(*args):
    """Run `topgrasp ARGS` in-process, on a wide terminal so tables never wrap."""
    return CliRunner().invoke(app, [str(a) for a in args], env={"COLUMNS": "200"})


def assert_fails(result, code: int, *words: str) -> str:
    """Exit `code`, one line on stderr starting with 'topgrasp: ' naming `words`, no traceback."""
    assert result.exit_code == code, (result.exit_code, result.stdout, result.stderr)
    # CliRunner catches whatever escapes the command; only a clean exit is allowed.
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert "Traceback" not in result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("topgrasp: "), lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def grasps_doc(path: Path) -> dict:
    doc = json.loads(path.read_text())
    jsonschema.validate(doc, schema())
    return doc


def without_timings(doc: dict) -> dict:
    return {k: v for k, v in doc.items() if k not in ("timings", "total_seconds")}


def files_in(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


@pytest.fixture(scope="module")
def seed_world_run(tmp_path_factory):
    """One `topgrasp detect data/samples/seed_world.ply -o out.json` for the whole module."""
    out = tmp_path_factory.mktemp("detect") / "seed_world.json"
    result = cli("detect", SEED_WORLD, "-o", out)
    return result, out


# ----------------------------------------------------------------------------- bad input


def _missing(d):
    return d / "missing.ply", ["missing.ply", "no such file"]


def _directory(d):
    (d / "folder.ply").mkdir()
    return d / "folder.ply", ["folder.ply", "directory"]


def _empty(d):
    (d / "empty.ply").write_bytes(b"")
    return d / "empty.ply", ["empty.ply", "empty"]


def _truncated_ply(d):
    p = d / "cut.ply"
    write_cloud(p, small_cloud())
    return cut(p, 5000), ["cut.ply", "truncated", "PLY"]


def _truncated_pcd(d):
    p = d / "cut.pcd"
    write_pcd(p, small_cloud())
    return cut(p, 3000), ["cut.pcd", "truncated", "PCD"]


def _all_nan(d):
    p = d / "nan.ply"
    write_cloud(p, Cloud(points=np.full((100, 3), np.nan), index=np.arange(100)))
    return p, ["nan.ply", "no finite points"]


def _xyz(d):
    (d / "cloud.xyz").write_text("0 0 0\n1 1 1\n")
    return d / "cloud.xyz", ["cloud.xyz", "unsupported extension", ".xyz"]


BAD_INPUTS = {
    "missing": _missing,
    "directory": _directory,
    "empty": _empty,
    "truncated_ply": _truncated_ply,
    "truncated_pcd": _truncated_pcd,
    "all_nan": _all_nan,
    "xyz": _xyz,
}


def _yaml(d, text):
    p = d / "bad.yaml"
    p.write_text(text)
    return p


# name -> (extra arguments built in a folder, words the message must hold)
BAD_USAGE = {
    "unknown_key": (
        lambda d: ["-c", _yaml(d, "table: {dist: 1}\n")],
        ["bad.yaml", "stage 'table'", "unknown option 'dist'", "distance_threshold"],
    ),
    "unknown_stage_in_config": (
        lambda d: ["-c", _yaml(d, "tabel: {distance_threshold: 1}\n")],
        ["bad.yaml", "unknown stage 'tabel'", "valid: seed, gripper, robot, sim, load"],
    ),
    "out_of_range_set": (
        lambda d: ["--set", "table.distance_threshold=-0.01"],
        ["stage 'table': 'distance_threshold' must be a float in (0, inf); got -0.01"],
    ),
    "out_of_range_yaml": (
        lambda d: ["-c", _yaml(d, "table: {distance_threshold: -0.01}\n")],
        ["bad.yaml: stage 'table': 'distance_threshold' must be a float in (0, inf); got -0.01"],
    ),
    "bad_set_syntax": (
        lambda d: ["--set", "table.distance_threshold"],
        ["--set 'table.distance_threshold'", "stage.option=value"],
    ),
    "bad_set_no_dot": (lambda d: ["--set", "table=0.01"], ["--set 'table=0.01'"]),
    "unknown_stage_in_set": (
        lambda d: ["--set", "tabel.distance_threshold=0.01"],
        ["unknown stage 'tabel'"],
    ),
    "missing_config": (lambda d: ["-c", d / "nope.yaml"], ["nope.yaml", "no such config file"]),
    "invalid_yaml": (
        lambda d: ["-c", _yaml(d, "table: {distance_threshold: [\n")],
        ["bad.yaml", "not valid YAML"],
    ),
}


def _outputs(folder: Path, command: str) -> list[Path]:
    """The output (and its report) a command would write in `folder`."""
    out = folder / ("out.json" if command == "detect" else "out.ply")
    return [out, report_path(out)] if command == "detect" else [out]


def _invoke(command: str, scene: Path, out: Path, extra=()):
    if command == "detect":
        return cli("detect", scene, "-o", out, *extra)
    return cli("stage", "crop", scene, "-o", out, *extra)


@pytest.mark.parametrize("command", ["detect", "stage"])
@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_file(tmp_path, case, command):
    scene, words = BAD_INPUTS[case](tmp_path)
    out = _outputs(tmp_path, command)[0]
    before = files_in(tmp_path)
    assert_fails(_invoke(command, scene, out), 1, *words)
    assert files_in(tmp_path) == before  # nothing written, no temporary file left


@pytest.mark.parametrize("command", ["detect", "stage"])
@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_file_keeps_existing_output(tmp_path, case, command):
    scene, words = BAD_INPUTS[case](tmp_path)
    outs = _outputs(tmp_path, command)
    for p in outs:
        p.write_bytes(PRECIOUS)
    before = files_in(tmp_path)
    assert_fails(_invoke(command, scene, outs[0]), 1, *words)
    assert files_in(tmp_path) == before


@pytest.mark.parametrize("command", ["detect", "stage"])
@pytest.mark.parametrize("case", list(BAD_USAGE))
def test_bad_config_or_option(tmp_path, case, command):
    build, words = BAD_USAGE[case]
    extra = build(tmp_path)
    outs = _outputs(tmp_path, command)
    outs[0].write_bytes(PRECIOUS)
    before = files_in(tmp_path)
    assert_fails(_invoke(command, SEED_WORLD, outs[0], extra), 2, *words)
    assert files_in(tmp_path) == before


@pytest.mark.parametrize("command", ["detect", "stage"])
def test_output_under_a_file_is_refused(tmp_path, command):
    (tmp_path / "file").write_bytes(PRECIOUS)
    out = tmp_path / "file" / "sub" / ("out.json" if command == "detect" else "out.ply")
    # A usage error found before any point is read (it used to run the whole pipeline first).
    assert_fails(_invoke(command, SEED_WORLD, out), 2, str(out.parent), "is a file")
    assert files_in(tmp_path) == {"file": PRECIOUS}


@pytest.mark.parametrize("command", ["detect", "stage"])
def test_output_onto_the_input_is_refused(tmp_path, command):
    scene = tmp_path / "plane.ply"
    write_cloud(scene, plane_cloud(2000))
    before = files_in(tmp_path)
    assert_fails(_invoke(command, scene, scene), 2, "plane.ply", "input")
    assert files_in(tmp_path) == before


def test_output_that_its_report_would_replace_is_refused(tmp_path):
    out = tmp_path / "grasps.md"
    out.write_bytes(PRECIOUS)
    assert_fails(cli("detect", SEED_WORLD, "-o", out), 2, "grasps.md", "report")
    assert out.read_bytes() == PRECIOUS


def test_report_path_that_is_a_directory_is_refused_before_running(tmp_path):
    out = tmp_path / "out.json"
    out.write_bytes(PRECIOUS)
    report_path(out).mkdir()
    assert_fails(cli("detect", SEED_WORLD, "-o", out), 2, "out.md", "directory")
    assert out.read_bytes() == PRECIOUS  # the JSON was not replaced before the report failed


def test_unknown_stage_name_in_stage_command(tmp_path):
    out = tmp_path / "out.ply"
    line = assert_fails(cli("stage", "nope", SEED_WORLD, "-o", out), 2, "unknown stage 'nope'")
    assert all(name in line for name in STAGES)
    assert not out.exists()
    out.write_bytes(PRECIOUS)
    assert_fails(cli("stage", "nope", SEED_WORLD, "-o", out), 2, "unknown stage 'nope'")
    assert files_in(tmp_path) == {"out.ply": PRECIOUS}


def test_several_inputs_one_bad_good_ones_still_written(tmp_path):
    _, _ = _all_nan(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    result = cli(
        "detect", SEED_WORLD, tmp_path / "missing.ply", tmp_path / "nan.ply", "-o", out, "-q"
    )
    assert result.exit_code == 1
    assert "Traceback" not in result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 2 and all(line.startswith("topgrasp: ") for line in lines), lines
    assert "missing.ply" in lines[0] and "nan.ply" in lines[1]
    assert sorted(p.name for p in out.iterdir()) == [
        "seed_world.grasps.json",
        "seed_world.grasps.md",
    ]
    assert grasps_doc(out / "seed_world.grasps.json")["status"] == "ok"


def test_exit_code_precedence_failure_over_no_grasp(tmp_path):
    write_cloud(tmp_path / "plane.ply", plane_cloud())
    out = tmp_path / "out"
    out.mkdir()
    result = cli("detect", tmp_path / "plane.ply", tmp_path / "missing.ply", "-o", out, "-q")
    assert result.exit_code == 1
    assert (out / "plane.grasps.json").is_file()


def test_console_script_exit_code_and_stderr(tmp_path):
    exe = Path(sys.executable).with_name("topgrasp")
    if not exe.exists():
        exe = shutil.which("topgrasp")
    assert exe, "the topgrasp console script is not installed"
    out = tmp_path / "out.json"
    proc = subprocess.run(
        [str(exe), "detect", str(tmp_path / "missing.ply"), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1
    assert proc.stdout == ""
    assert proc.stderr.splitlines() == [f"topgrasp: {tmp_path / 'missing.ply'}: no such file"]
    assert not out.exists()


def test_set_seed_with_an_option_is_a_usage_error():
    assert_fails(cli("config", "show", "--set", "seed.x=1"), 2, "seed.x=1")


# ----------------------------------------------------------------------------- commands


def test_stages_list_in_pipeline_order():
    result = cli("stages", "list")
    assert result.exit_code == 0
    names = result.stdout.splitlines()
    assert names == list(STAGES)
    assert names[0] == "load" and names[-1] == "write"
    have: set[str] = set()
    for name in names:  # every stage's needs come from the stages before it
        assert STAGES[name].requires <= have, name
        have |= STAGES[name].provides


@pytest.mark.parametrize("name", list(STAGES))
def test_stages_show_lists_options_with_defaults(name):
    from topgrasp.options import fields_of, yaml_value

    result = cli("stages", "show", name)
    assert result.exit_code == 0, result.stderr
    assert result.stdout.startswith(f"{name}: {STAGES[name].summary}")
    for option, default, *_ in fields_of(STAGES[name].Config):
        row = next(
            (line for line in result.stdout.splitlines() if re.match(rf"│ {option}\s+│", line)),
            None,
        )
        assert row is not None, option
        assert yaml_value(default) in row, (option, default, row)  # as YAML says it


def test_stages_show_table_defaults():
    out = cli("stages", "show", "table").stdout
    assert re.search(r"distance_threshold\s*│\s*0\.01\s*│\s*a float in \(0, inf\)", out)
    assert re.search(r"iterations\s*│\s*1000\s*│", out)


def test_stages_show_unknown_exits_2():
    assert_fails(cli("stages", "show", "nope"), 2, "unknown stage 'nope'")


@pytest.mark.parametrize("name", ["default.yaml", "seed-pcl.yaml", "seed-alphashape.yaml"])
def test_config_validate_shipped(name):
    result = cli("config", "validate", CONFIGS / name)
    assert result.exit_code == 0, result.stderr
    assert "valid" in result.stdout


def test_config_validate_bad_file(tmp_path):
    bad = _yaml(tmp_path, "seed: 0\ncluster: {tolerance: 0.02, min_pts: 5}\n")
    assert_fails(cli("config", "validate", bad), 2, "bad.yaml", "stage 'cluster'", "'min_pts'")


def test_config_validate_missing_file(tmp_path):
    assert_fails(cli("config", "validate", tmp_path / "no.yaml"), 2, "no.yaml")


def test_config_show_with_set():
    result = cli("config", "show", "--set", "table.distance_threshold=0.02")
    assert result.exit_code == 0
    shown = yaml.safe_load(result.stdout)
    assert shown["table"]["distance_threshold"] == 0.02
    assert list(shown) == ["seed", "gripper", "robot", "sim", *STAGES]


def test_config_show_bad_set():
    assert_fails(
        cli("config", "show", "--set", "hull.backend=qhull"),
        2,
        "stage 'hull'",
        "'backend'",
        "'qhull'",
    )


def test_version():
    result = cli("--version")
    assert result.exit_code == 0
    assert result.stdout.strip() == f"topgrasp {__version__}"


def test_help():
    result = cli("--help")
    assert result.exit_code == 0
    for command in ("detect", "stage", "stages", "config", "synth"):
        assert command in result.stdout


def test_help_imports_nothing_heavy():
    code = (
        "import sys; from typer.testing import CliRunner; from cli.main import app; "
        "r = CliRunner().invoke(app, ['--help']); assert r.exit_code == 0; "
        "print(sorted(m for m in ('open3d', 'shapely', 'scipy', 'topgrasp.pipeline', 'rich') "
        "if m in sys.modules))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


# ----------------------------------------------------------------------------- detect


def test_detect_exit_0_and_valid_json(seed_world_run):
    result, out = seed_world_run
    assert result.exit_code == 0, result.stderr
    assert result.stderr == ""
    doc = grasps_doc(out)
    assert doc["status"] == "ok"
    assert doc["input"]["path"] == str(SEED_WORLD)
    assert len(doc["objects"]) >= 1
    # every object has grasps, or a status that says why not (the 0.1 m cube is wider than
    # the default gripper opens)
    assert all(obj["grasps"] or obj["status"].startswith("no_grasp: ") for obj in doc["objects"])
    assert sum(bool(obj["grasps"]) for obj in doc["objects"]) >= 2
    assert [t["stage"] for t in doc["timings"]] == list(STAGES)  # write's too (issue 13)
    assert doc["total_seconds"] == pytest.approx(sum(t["seconds"] for t in doc["timings"]))


def test_detect_writes_report_beside_json(seed_world_run):
    _, out = seed_world_run
    report = report_path(out)
    assert report == out.with_suffix(".md") and report.is_file()
    text = report.read_text()
    assert text.startswith(f"# topgrasp quality report: {SEED_WORLD}")
    assert "- status: ok" in text


def test_detect_lists_objects_on_terminal(seed_world_run):
    result, out = seed_world_run
    doc = json.loads(out.read_text())
    assert f"{len(doc['objects'])} objects" in result.stdout
    for obj in doc["objects"]:
        row = rf"^\s*{obj['id']}\s+{obj['n_points']}\s"
        assert re.search(row, result.stdout, re.MULTILINE), obj["id"]
    assert f"wrote {out}" in result.stdout


def test_detect_quiet_prints_nothing(tmp_path):
    result = cli("detect", SEED_WORLD, "-o", tmp_path / "q.json", "-q")
    assert result.exit_code == 0
    assert result.stdout == "" and result.stderr == ""


def test_detect_several_into_directory(tmp_path, seed_world_run):
    result = cli("detect", SEED_WORLD, OBLIQUE, "-o", tmp_path, "-q")
    assert result.exit_code == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "seed_world.grasps.json",
        "seed_world.grasps.md",
        "seed_world_oblique.grasps.json",
        "seed_world_oblique.grasps.md",
    ]
    one = grasps_doc(tmp_path / "seed_world.grasps.json")
    assert grasps_doc(tmp_path / "seed_world_oblique.grasps.json")["input"]["path"] == str(OBLIQUE)
    # The same scene gives the same grasps alone or in a batch.
    assert without_timings(one) == without_timings(json.loads(seed_world_run[1].read_text()))


def test_detect_default_output_in_working_directory(tmp_path, monkeypatch):
    write_cloud(tmp_path / "plane.ply", plane_cloud(3000))
    monkeypatch.chdir(tmp_path)
    result = cli("detect", "plane.ply", "-q")
    assert result.exit_code == 3
    assert (tmp_path / "plane.grasps.json").is_file() and (tmp_path / "plane.grasps.md").is_file()


def test_detect_same_file_name_twice_exits_2_before_running(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    # The second file does not even exist: had anything run, this would be exit 1.
    other = tmp_path / "elsewhere" / "seed_world.ply"
    line = assert_fails(
        cli("detect", SEED_WORLD, other, "-o", out),
        2,
        str(SEED_WORLD),
        str(other),
        "seed_world.grasps.json",
    )
    assert "would both write" in line
    assert list(out.iterdir()) == []


def test_detect_several_into_a_file_exits_2(tmp_path):
    out = tmp_path / "one.json"
    assert_fails(
        cli("detect", SEED_WORLD, OBLIQUE, "-o", out), 2, "--output", "one.json", "directory"
    )
    assert not out.exists()


# ----------------------------------------------------------------------------- scene statuses


@pytest.fixture(scope="module")
def status_scenes(tmp_path_factory):
    d = tmp_path_factory.mktemp("status")
    plane = plane_cloud()
    write_cloud(d / "plane.ply", plane)
    far = Cloud(points=plane.points + [0.0, 0.0, 5.0], index=plane.index)  # beyond z_max 1.5
    write_cloud(d / "far.ply", far)
    return d


@pytest.mark.parametrize("stem, status", [("plane", "no_objects"), ("far", "no_points")])
def test_scene_without_grasps_exits_3_and_writes_json(status_scenes, tmp_path, stem, status):
    out = tmp_path / f"{stem}.json"
    result = cli("detect", status_scenes / f"{stem}.ply", "-o", out)
    assert result.exit_code == 3, result.stderr
    assert result.stderr == ""
    doc = grasps_doc(out)
    assert doc["status"].startswith(status + ":"), doc["status"]
    assert doc["objects"] == []
    assert report_path(out).is_file()
    assert status in result.stdout


def test_no_grasp_and_ok_together_exit_3(status_scenes, tmp_path):
    result = cli("detect", SEED_WORLD, status_scenes / "plane.ply", "-o", tmp_path, "-q")
    assert result.exit_code == 3
    assert grasps_doc(tmp_path / "seed_world.grasps.json")["status"] == "ok"
    assert grasps_doc(tmp_path / "plane.grasps.json")["status"].startswith("no_objects")
