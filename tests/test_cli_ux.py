"""The command line's conventions (issue 11): presets that install with the package, output
folders made as needed, stdin and stdout, -q/-v, help texts and terminal tables."""

from __future__ import annotations

import json
import re
import subprocess

import pytest
import tomllib
from typer.testing import CliRunner

from cli.main import app
from tests.command import ROOT, argv, env
from topgrasp.presets import FOLDER, presets


def cli(*args, **kwargs):
    return CliRunner().invoke(app, [str(a) for a in args], env={"COLUMNS": "200"}, **kwargs)


def topgrasp(*args, cwd, stdin=None):
    """The real command, as a process started in `cwd`."""
    return subprocess.run(
        argv() + [str(a) for a in args],
        cwd=cwd,
        env=env(),
        input=stdin,
        capture_output=True,
        timeout=300,
    )


# ----------------------------------------------------------------------------- presets (4)


def test_presets_are_package_data_and_configs_is_the_same_folder():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = project["tool"]["setuptools"]["package-data"]["topgrasp.presets"]
    assert all(any(p.match(pat) for pat in patterns) for p in FOLDER.glob("*.yaml"))
    # one source of truth: the checkout's configs/ is the package's folder, not a copy
    assert (ROOT / "configs").resolve() == FOLDER
    assert set(presets()) == {"default", "seed-pcl", "seed-alphashape"}


def test_config_presets_lists_each_with_its_description(tmp_path):
    done = topgrasp("config", "presets", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.decode().splitlines()
    assert lines[0] == "default: What we recommend: the built-in defaults, every option listed."
    assert [line.split(":")[0] for line in lines] == ["default", "seed-alphashape", "seed-pcl"]


def test_preset_works_outside_the_checkout(tmp_path):
    done = topgrasp("config", "show", "--preset", "seed-pcl", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "backend: pcl" in done.stdout.decode()
    shown = topgrasp("config", "show", "-c", FOLDER / "seed-pcl.yaml", cwd=tmp_path)
    assert shown.stdout == done.stdout


@pytest.mark.parametrize(
    "command",
    [
        ["detect", "x.ply"],
        ["eval", "scans"],
        ["stage", "crop", "x.ply", "-o", "y.ply"],
        ["config", "show"],
    ],
)
def test_every_command_with_config_takes_preset(command, tmp_path):
    result = cli(*command, "--preset", "nope")
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == (
        "topgrasp: --preset 'nope': no such preset; valid: "
        "default, seed-alphashape, seed-pcl (topgrasp config "
        "presets)"
    )


def test_preset_and_config_together_is_a_usage_error():
    result = cli("config", "show", "--preset", "default", "-c", FOLDER / "default.yaml")
    assert result.exit_code == 2 and "give one of them" in result.stderr


def test_readme_config_path_outside_the_checkout_names_the_preset(tmp_path):
    done = topgrasp("config", "show", "-c", "configs/seed-pcl.yaml", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.decode().strip() == (
        "topgrasp: configs/seed-pcl.yaml: no such config file (the preset shipped with "
        "topgrasp: --preset seed-pcl)"
    )


# ------------------------------------------------------------- missing output folders (5)

SAMPLES = ROOT / "data" / "samples"
SEED_WORLD = SAMPLES / "seed_world.ply"
LABELS = SAMPLES / "grasp_labels"


@pytest.mark.parametrize(
    "output, written",
    [
        ("seed/pcl.json", ["seed/pcl.json", "seed/pcl.md"]),  # one scene: a file
        ("out/", ["out/seed_world.grasps.json", "out/seed_world.grasps.md"]),  # '/': a folder
    ],
)
def test_detect_makes_the_output_folders(tmp_path, monkeypatch, output, written):
    monkeypatch.chdir(tmp_path)
    result = cli("detect", SEED_WORLD, "-o", output, "-q")
    assert result.exit_code == 0, result.output
    assert sorted(
        str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file()
    ) == sorted(written)


def test_detect_several_scenes_makes_the_output_folder(tmp_path):
    scenes = [SEED_WORLD, SAMPLES / "seed_world_banana.ply"]
    result = cli("detect", *scenes, "-o", tmp_path / "a" / "b", "-q")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in (tmp_path / "a" / "b").iterdir()) == [
        "seed_world.grasps.json",
        "seed_world.grasps.md",
        "seed_world_banana.grasps.json",
        "seed_world_banana.grasps.md",
    ]


def test_a_failed_run_leaves_no_folder_it_made(tmp_path):
    bad = tmp_path / "bad.ply"
    bad.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 5\n")  # cut short
    result = cli("detect", bad, "-o", tmp_path / "new" / "deeper" / "g.json")
    assert result.exit_code == 1, result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.ply"]


def test_stage_view_and_learn_make_their_output_folders(tmp_path):
    assert cli("stage", "load", SEED_WORLD, "-o", tmp_path / "s" / "1.ply").exit_code == 0
    assert (tmp_path / "s" / "1.ply").is_file()
    assert cli("detect", SEED_WORLD, "-o", tmp_path / "g.json", "-q").exit_code == 0
    result = cli("view", tmp_path / "g.json", "-o", tmp_path / "pics" / "g.png")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "pics" / "g.png").is_file()
    result = cli("learn", "train", LABELS, "-o", tmp_path / "models" / "m.json", "--model", "lr")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "models" / "m.json").is_file()
    result = cli("learn", "table", LABELS, "-o", tmp_path / "tab" / "le", "--folds", "2")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in (tmp_path / "tab" / "le").iterdir()) == ["table.json", "table.md"]


def test_non_regular_outputs_are_still_refused(tmp_path):
    result = cli("detect", SEED_WORLD, "-o", "/dev/null")
    assert result.exit_code == 2 and "character device" in result.stderr
    (tmp_path / "d").mkdir()
    result = cli("stage", "load", SEED_WORLD, "-o", tmp_path / "d")
    assert result.exit_code == 2 and "it is a directory" in result.stderr


# ------------------------------------------------------------------- stdin and stdout (9)


def test_detect_reads_stdin_and_writes_only_the_json_to_stdout(tmp_path):
    done = topgrasp("detect", "-", "-o", "-", cwd=tmp_path, stdin=SEED_WORLD.read_bytes())
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)  # nothing but the JSON on stdout
    assert doc["input"]["path"] == "-" and doc["objects"]
    assert "3 objects" in done.stderr.decode()  # the table went to stderr
    assert list(tmp_path.iterdir()) == []  # no sidecars (.md, .npy), no spooled copy
    # the same grasps as from the file
    from_file = topgrasp("detect", SEED_WORLD, "-o", "-", "-q", cwd=tmp_path)
    assert from_file.stderr == b""
    assert json.loads(from_file.stdout)["objects"] == doc["objects"]


def test_detect_stdin_pcd_by_its_header(tmp_path):
    from topgrasp.io.clouds import read_cloud, write_pcd

    write_pcd(tmp_path / "s.pcd", read_cloud(SEED_WORLD).cloud)
    done = topgrasp("detect", "-", "-q", cwd=tmp_path, stdin=(tmp_path / "s.pcd").read_bytes())
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["input"]["format"].startswith("pcd")
    assert done.stderr == b""


def test_detect_stdin_into_a_file_names_the_input_dash(tmp_path):
    done = topgrasp(
        "detect", "-", "-o", "g.json", "-q", cwd=tmp_path, stdin=SEED_WORLD.read_bytes()
    )
    assert done.returncode == 0 and done.stdout == b"", done.stderr
    assert json.loads((tmp_path / "g.json").read_text())["input"]["path"] == "-"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json", "g.md"]


@pytest.mark.parametrize(
    "data, words",
    [
        (b"", "standard input is empty"),
        (b"hello\n", "neither a PLY nor a PCD"),
        (b"ply\nformat ascii 1.0\nelement vertex 9\n", "-: "),
    ],
)
def test_detect_bad_stdin_is_one_line_naming_it(tmp_path, data, words):
    done = topgrasp("detect", "-", cwd=tmp_path, stdin=data)
    assert done.returncode == 1 and done.stdout == b""
    lines = done.stderr.decode().splitlines()
    assert len(lines) == 1 and lines[0].startswith("topgrasp: -: ") and words in lines[0]
    assert "stdin.ply" not in lines[0]  # the spooled copy is not the user's file


@pytest.mark.parametrize(
    "args, words",
    [
        (["-", str(SEED_WORLD)], "stdin holds one scene"),
        ([str(SEED_WORLD), str(SEED_WORLD), "-o", "-"], "stdout takes one scene"),
        ([str(SEED_WORLD), "-o", "-", "--format", "graspnet"], "no graspnet array"),
    ],
)
def test_detect_stdin_stdout_misuse_is_a_usage_error(args, words):
    result = cli("detect", *args)
    assert result.exit_code == 2 and words in result.stderr, result.output


# -------------------------------------------------------------------- --quiet, --verbose (10)


def command_paths():
    from typer.main import get_command

    def walk(group, prefix=()):  # through Click's lookups: learn's commands are made on demand
        for name in group.list_commands(None):
            sub = group.get_command(None, name)
            if hasattr(sub, "list_commands"):
                yield from walk(sub, prefix + (name,))
            else:
                yield prefix + (name,), sub

    return list(walk(get_command(app)))


REQUIRED = {
    ("detect",): ["x.ply"],
    ("stage",): ["load", "x.ply", "-o", "y.ply"],
    ("view",): ["x.json"],
    ("sim",): ["x.json"],
    ("stages", "show"): ["hull"],
    ("config", "validate"): ["x"],
    ("learn", "cv"): ["x"],
    ("learn", "table"): ["x"],
    ("learn", "train"): ["x", "-o", "y"],
    ("learn", "generate"): ["x"],
}


@pytest.mark.parametrize(
    "path, command", command_paths(), ids=lambda p: " ".join(p) if isinstance(p, tuple) else ""
)
def test_every_command_takes_quiet_and_verbose(path, command):
    options = {o for p in command.params for o in p.opts}
    assert {"--quiet", "-q", "--verbose", "-v"} <= options, path
    result = cli(*path, *REQUIRED.get(path, []), "-q", "-v")
    assert result.exit_code == 2 and "--quiet and --verbose" in result.stderr, result.output


def test_quiet_prints_only_errors(tmp_path):
    from tests.clouds import plane_cloud
    from topgrasp.io.clouds import write_cloud

    result = cli("detect", SEED_WORLD, "-o", tmp_path / "g.json", "-q")
    assert (result.exit_code, result.stdout, result.stderr) == (0, "", "")
    write_cloud(tmp_path / "plane.ply", plane_cloud())
    result = cli("detect", tmp_path / "plane.ply", "-o", tmp_path / "p.json", "-q")
    # no grasp: the exit code and the JSON's status say it; -q prints nothing
    assert (result.exit_code, result.stdout, result.stderr) == (3, "", "")
    for args in (
        ["view", tmp_path / "g.json"],
        ["stage", "load", SEED_WORLD, "-o", tmp_path / "1.ply"],
        ["config", "validate", FOLDER / "seed-pcl.yaml"],
        ["learn", "train", LABELS, "-o", tmp_path / "m.json", "--model", "lr"],
    ):
        result = cli(*args, "-q")
        assert (result.exit_code, result.stdout, result.stderr) == (0, "", ""), args
    result = cli("detect", tmp_path / "missing.ply", "-q")  # errors still show
    assert result.exit_code == 1 and "missing.ply" in result.stderr


def test_quiet_keeps_what_the_command_is_run_to_print():
    assert cli("config", "show", "-q").stdout.startswith("seed: 0")
    assert cli("stages", "list", "-q").stdout.split()[0] == "load"
    assert cli("config", "presets", "-q").stdout.startswith("default: ")


def test_verbose_prints_each_stage_time(tmp_path):
    result = cli("detect", SEED_WORLD, "-o", tmp_path / "g.json", "-v")
    assert result.exit_code == 0
    timings = result.stdout.splitlines()[-1]
    assert timings.startswith("load ") and " write " in timings and timings.endswith(" ms")
    result = cli("stage", "load", SEED_WORLD, "-o", tmp_path / "1.ply", "-v")
    assert result.exit_code == 0 and re.fullmatch(r"load \d+ ms", result.stdout.splitlines()[-1])


# -------------------------------------------------------------------- terminal tables (13)


@pytest.fixture(scope="module")
def seed_world_doc(tmp_path_factory):
    out = tmp_path_factory.mktemp("tables") / "g.json"
    assert cli("detect", SEED_WORLD, "-o", out, "-q").exit_code == 0
    return json.loads(out.read_text())


def table_text(doc, width=200) -> str:
    from io import StringIO

    from rich.console import Console

    from cli.detect import print_scene

    buffer = StringIO()
    print_scene(doc, None, Console(file=buffer, width=width))
    return buffer.getvalue()


def test_force_closure_is_yes_or_no(seed_world_doc):
    text = table_text(seed_world_doc)
    fc = [
        line.split()[-3]
        for line in text.splitlines()
        if line.strip().endswith(tuple("0123456789"))
        and ("axis" in line or "rim" in line or "antipodal" in line)
    ]
    assert fc and set(fc) <= {"yes", "no"}, text
    assert "1.000" not in text


def test_one_object_is_singular_and_none_prints_a_line(seed_world_doc):
    one = {**seed_world_doc, "objects": seed_world_doc["objects"][:1]}
    assert (
        table_text(one)
        .splitlines()[0]
        .endswith(f": 1 object, {one['total_seconds'] * 1000:.0f} ms, status ok")
    )
    none = {**seed_world_doc, "objects": [], "status": "no_objects: none"}
    assert table_text(none).strip().splitlines() == [
        f"{SEED_WORLD}: 0 objects, {none['total_seconds'] * 1000:.0f} ms, status no_objects: none"
    ]  # the line, and no empty table


def test_a_long_title_is_not_wrapped_inside_the_path(seed_world_doc):
    doc = {
        **seed_world_doc,
        "input": {
            **seed_world_doc["input"],
            "path": "/a/very/long/" + "folder/" * 12 + "scene.ply",
        },
    }
    first = table_text(doc, width=60).splitlines()[0]
    assert first.startswith(doc["input"]["path"] + ": 3 objects")


def test_a_narrow_terminal_loses_the_last_columns_and_no_value_is_cut(seed_world_doc):
    lines = table_text(seed_world_doc, width=62).splitlines()
    assert "…" not in "\n".join(lines) and max(map(len, lines[1:])) <= 62, lines
    assert lines[2].split()[-2:] == ["score", "fc"], lines
    assert "(min mu, eps: no room in this terminal; the JSON has them)" in lines
    assert table_text(seed_world_doc, width=200).splitlines()[2].split()[-2:] == ["mu", "eps"]


def test_seed_metrics_are_labelled_as_the_seeds(tmp_path):
    result = cli("detect", SEED_WORLD, "-o", tmp_path / "g.json", "--set", "grasp.method=seed")
    head = next(line for line in result.stdout.splitlines() if line.lstrip().startswith("obj"))
    assert head.split()[-6:] == ["seed", "msv", "seed", "vew", "seed", "gii"], head


# ------------------------------------------------------------------------------ help (12)


def help_text(*path) -> str:
    result = CliRunner().invoke(app, [*path, "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0
    return result.stdout


@pytest.mark.parametrize(
    "path",
    [(), ("stages",)] + [p for p, _ in command_paths()],
    ids=lambda p: " ".join(p) or "topgrasp",
)
def test_help_shows_no_python_type_names(path):
    text = help_text(*path)
    assert "<bool>" not in text and "list[" not in text


@pytest.mark.parametrize(
    "path, option, listed",
    [
        (("detect",), "--format", "json | graspnet"),
        (("detect",), "--preset", "default | seed-alphashape | seed-pcl"),
        (("eval",), "--executor", "process | dask"),
        (("synth",), "--suite", "samples | failure-modes"),
        (("learn", "cv"), "--model", "lr | lwr"),
        (("learn", "cv"), "--features", "planar | ellipsoid | ellipsoid-unit"),
        (("learn", "cv"), "--weights", "gaussian | boundary | geometry"),
        (("learn", "cv"), "--orient", "none | oracle | label-free | sign-free"),
    ],
)
def test_help_lists_the_choices(path, option, listed):
    line = next(line for line in help_text(*path).splitlines() if f" {option} " in line)
    assert listed in line, line


def test_the_cli_choices_are_the_librarys():
    """eval's, written out in cli/ (the runner loads numpy); learn's come from
    topgrasp.learn.settings itself."""
    from typing import get_args

    from cli.eval import Executors
    from topgrasp.eval.runner import EXECUTORS

    assert get_args(Executors) == EXECUTORS


def test_a_bad_choice_is_one_line_exit_2():
    result = cli("detect", "x.ply", "--format", "csv")
    assert result.exit_code == 2
    assert result.stderr == (
        "topgrasp: invalid value for '--format': 'csv' is not one of "
        "'json', 'graspnet' (see 'topgrasp detect --help')\n"
    )


def test_stages_show_write_names_the_files_and_cuts_nothing():
    result = CliRunner().invoke(app, ["stages", "show", "write"], env={"COLUMNS": "80"})
    text = " ".join(result.stdout.replace("│", " ").split())
    assert "…" not in result.stdout
    assert "scene.grasps.md" in text and "<output>.md" not in text
    assert "false" in text.split()  # YAML's spelling, not Python's
    robot = CliRunner().invoke(app, ["stages", "show", "robot"], env={"COLUMNS": "80"})
    assert "null" in robot.stdout.split() and "None" not in robot.stdout


# ------------------------------------------------------------------------ completion (11)


def test_shell_completion_is_offered_and_completes_commands_and_choices(tmp_path):
    shown = topgrasp("--show-completion", "bash", cwd=tmp_path)
    assert shown.returncode == 0 and b"_topgrasp_completion" in shown.stdout

    def complete(*words):
        return (
            subprocess.run(
                argv() + [],
                cwd=tmp_path,
                capture_output=True,
                timeout=60,
                env=env(
                    _TOPGRASP_COMPLETE="complete_bash",
                    COMP_WORDS=" ".join(("topgrasp",) + words),
                    COMP_CWORD=str(len(words)),
                ),
            )
            .stdout.decode()
            .split()
        )

    assert complete("det") == ["detect"]
    assert complete("detect", "--format", "") == ["json", "graspnet"]


# --------------------------------------------------------- a missing orientation model (15)


@pytest.mark.parametrize("output", ["g.json", "-"])
def test_a_missing_orientation_model_exits_2_before_the_scene(tmp_path, output):
    done = topgrasp(
        "detect", SEED_WORLD, "-o", output, "--orientation-model", "missing.json", cwd=tmp_path
    )
    assert done.returncode == 2 and done.stdout == b""
    assert done.stderr.decode() == (
        "topgrasp: orientation.model: missing.json: no such model file\n"
    )
    assert list(tmp_path.iterdir()) == []
