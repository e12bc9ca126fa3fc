"""The command line's outputs and errors under hostile conditions (issue 10, output side).

An output path that is a FIFO, a device or a socket is refused, never replaced; a symlink
loop, a full disk, an immutable target or a rename refused half-way are one line naming the
file, and the earlier set of results survives whole; a stop signal during the write leaves
no temporary file; the orientation model is read before any scene; usage errors are one
line; Python warnings never reach stderr.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import stat
import subprocess
import time
from pathlib import Path

import pytest

from tests import command
from tests.clouds import plane_cloud
from tests.io.test_atomic import fail_nth_replace
from tests.test_cli import PRECIOUS, SAMPLES, SEED_WORLD, assert_fails, cli, files_in
from topgrasp.io.clouds import write_cloud

LABELS = SAMPLES / "grasp_labels"


@pytest.fixture(scope="module")
def plane(tmp_path_factory) -> Path:
    """A bare table: detect runs every stage on it in a blink, and finds no grasp."""
    path = tmp_path_factory.mktemp("scenes") / "plane.ply"
    write_cloud(path, plane_cloud(4000))
    return path


def previous_set(folder: Path) -> dict[str, bytes]:
    """A grasps JSON and its report from an 'earlier run' in `folder`."""
    (folder / "out.json").write_bytes(PRECIOUS)
    (folder / "out.md").write_bytes(PRECIOUS + b"(report)\n")
    return files_in(folder)


def special_file(folder: Path, kind: str) -> Path:
    path = folder / kind
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "device":  # a /dev/null of our own: a failing test replaces only this node
        try:
            os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        except OSError:
            pytest.skip("mknod needs root")
    elif kind == "socket":
        import socket

        with socket.socket(socket.AF_UNIX) as s:
            s.bind(str(path))
    return path


# ----------------------------------------------------------------------------- what is refused


@pytest.mark.parametrize("kind", ["fifo", "device", "socket"])
def test_detect_refuses_an_output_that_is_not_a_regular_file(tmp_path, plane, kind):
    target = special_file(tmp_path, kind)
    mode = os.stat(target).st_mode
    assert_fails(cli("detect", plane, "-o", target), 2, str(target), "not a regular file")
    assert os.stat(target).st_mode == mode
    assert sorted(p.name for p in tmp_path.iterdir()) == [kind]  # no kind.md beside it


def test_detect_refuses_a_report_path_that_is_a_fifo(tmp_path, plane):
    special_file(tmp_path, "fifo")
    os.rename(tmp_path / "fifo", tmp_path / "out.md")
    assert_fails(cli("detect", plane, "-o", tmp_path / "out.json"), 2, "out.md", "FIFO")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.md"]


@pytest.mark.parametrize(
    "name, args",
    [
        ("out.png", lambda d, t: ["view", d / "g.json", "-o", t]),
        ("s.ply", lambda d, t: ["stage", "crop", SEED_WORLD, "-o", t]),
        ("m.json", lambda d, t: ["learn", "train", LABELS, "-o", t]),
        ("out.png", lambda d, t: ["detect", SEED_WORLD, "-o", d / "g.json", "--viz", t]),
    ],
    ids=["view", "stage", "learn train", "detect --viz"],
)
def test_every_command_refuses_a_fifo_output(tmp_path, name, args):
    target = tmp_path / name
    os.mkfifo(target)
    assert_fails(cli(*args(tmp_path, target)), 2, str(target), "FIFO")
    assert stat.S_ISFIFO(os.stat(target).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_symlink_loops_are_named(tmp_path, plane):
    (tmp_path / "a.ply").symlink_to(tmp_path / "b.ply")
    (tmp_path / "b.ply").symlink_to(tmp_path / "a.ply")
    assert_fails(
        cli("detect", tmp_path / "a.ply", "-o", tmp_path / "g.json"), 1, "a.ply", "symbolic links"
    )
    assert_fails(cli("detect", plane, "-o", tmp_path / "a.ply"), 2, "a.ply", "symlink loop")


def test_a_read_only_folder_is_refused_before_anything_runs(tmp_path, monkeypatch):
    # Root writes anywhere (chmod changes nothing), but not into an immutable folder or a
    # read-only file system; both make os.access say no, which is what is simulated here.
    folder = tmp_path / "ro"
    folder.mkdir()
    real_access = os.access
    monkeypatch.setattr(
        os,
        "access",
        lambda p, mode, **kw: False if Path(p) == folder else real_access(p, mode, **kw),
    )
    missing = tmp_path / "missing.ply"  # the scene is never read: the output comes first
    assert_fails(cli("detect", missing, "-o", folder / "g.json"), 2, str(folder), "not writable")


def test_an_immutable_report_is_refused_and_kept(tmp_path, plane):
    before = previous_set(tmp_path)
    if (
        subprocess.run(["chattr", "+i", str(tmp_path / "out.md")], capture_output=True).returncode
        != 0
    ):
        pytest.skip("chattr +i is not available here")
    try:
        assert_fails(cli("detect", plane, "-o", tmp_path / "out.json"), 2, "out.md", "immutable")
    finally:
        subprocess.run(["chattr", "-i", str(tmp_path / "out.md")])
    assert files_in(tmp_path) == before


# ----------------------------------------------------------------------------- failing writes


def test_a_full_disk_is_one_line_and_the_earlier_set_survives(tmp_path, plane, monkeypatch):
    before = previous_set(tmp_path)
    real = Path.write_text

    def full_for_the_report(self, *args, **kwargs):
        if ".out.md.tmp" in self.name:  # the JSON's temporary file is written already
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", full_for_the_report)
    assert_fails(
        cli("detect", plane, "-o", tmp_path / "out.json"),
        1,
        f"{tmp_path / 'out.md'}: cannot write: No space left on device",
    )
    assert files_in(tmp_path) == before  # neither file replaced, no temporary file


def test_a_rename_refused_during_the_commit_keeps_the_earlier_set(tmp_path, plane, monkeypatch):
    before = previous_set(tmp_path)
    fail_nth_replace(monkeypatch, 2, errno.EPERM)  # out.json is in place already: put back
    assert_fails(
        cli("detect", plane, "-o", tmp_path / "out.json"), 1, "out.md", "Operation not permitted"
    )
    assert files_in(tmp_path) == before


def test_the_file_size_limit_is_a_full_disk_in_a_real_process(tmp_path, plane):
    # RLIMIT_FSIZE: a write past it fails with EFBIG (Python ignores SIGXFSZ), as a full
    # disk does with ENOSPC, in a process of its own.
    before = previous_set(tmp_path)
    setup = "import resource\nresource.setrlimit(resource.RLIMIT_FSIZE, (1000, 1000))"
    done = command.run(setup, "detect", plane, "-o", tmp_path / "out.json", "-q")
    assert done.returncode == 1, done.stderr
    assert done.stderr.count("\n") == 1 and "File too large" in done.stderr
    assert "out.json" in done.stderr and "internal error" not in done.stderr
    assert files_in(tmp_path) == before


# ----------------------------------------------------------------------------- signals


SLOW_REPORT = """
import time
import topgrasp.stages.write as write
real = write.markdown
def slow(doc):  # the JSON's temporary file waits beside out.json meanwhile
    time.sleep(60)
    return real(doc)
write.markdown = slow
"""


@pytest.mark.parametrize(
    "sig, code, word",
    [(signal.SIGTERM, 143, "stopped (SIGTERM)"), (signal.SIGINT, 130, "interrupted (SIGINT)")],
)
def test_a_stop_signal_while_writing_leaves_no_temporary_file(tmp_path, plane, sig, code, word):
    before = previous_set(tmp_path)
    run = subprocess.Popen(
        [*command.argv(SLOW_REPORT), "detect", str(plane), "-o", str(tmp_path / "out.json"), "-q"],
        env=command.env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 60
    while not any(".tmp" in p.name for p in tmp_path.iterdir()):
        assert run.poll() is None and time.time() < deadline, run.communicate()
        time.sleep(0.05)
    run.send_signal(sig)
    _, err = run.communicate(timeout=30)
    assert run.returncode == code, err
    assert err.splitlines() == [f"topgrasp: {word}"]
    assert files_in(tmp_path) == before


WRAPPED_STOP = """
import os, signal, time
import topgrasp.stages.write as write
def interrupted_import(doc):  # as pybind11 reports a signal arriving in a module's init
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(30)
    except BaseException as stop:
        raise ImportError("initialization failed") from stop
write.markdown = interrupted_import
"""


def test_a_stop_signal_wrapped_by_an_extension_import_is_still_a_stop(tmp_path, plane):
    before = previous_set(tmp_path)
    done = command.run(WRAPPED_STOP, "detect", plane, "-o", tmp_path / "out.json", "-q", timeout=60)
    assert done.returncode == 130, done.stderr
    assert done.stderr.splitlines() == ["topgrasp: interrupted (SIGINT)"]
    assert files_in(tmp_path) == before


# ----------------------------------------------------------------------------- before the work


def test_the_orientation_model_is_read_before_any_scene(tmp_path):
    (tmp_path / "model.json").write_text("root:x:0:0:root:/root:/bin/bash\n")
    missing = tmp_path / "missing.ply"  # a scene error would be exit 1: the model comes first
    assert_fails(
        cli(
            "detect",
            missing,
            "-o",
            tmp_path / "g.json",
            "--orientation-model",
            tmp_path / "model.json",
        ),
        2,
        "orientation.model",
        "model.json",
        "not valid JSON",
    )
    assert_fails(
        cli(
            "detect",
            missing,
            "-o",
            tmp_path / "g.json",
            "--orientation-model",
            tmp_path / "none.json",
        ),
        2,
        "none.json",
        "no such model file",
    )
    config = tmp_path / "c.yaml"
    config.write_text(f"orientation: {{model: {tmp_path / 'model.json'}}}\n")
    assert_fails(cli("config", "validate", config), 2, "model.json")
    assert_fails(cli("eval", tmp_path, "-c", config, "-o", tmp_path / "ev"), 2, "model.json")
    assert_fails(
        cli("stage", "orientation", missing, "-o", tmp_path / "s.ply", "-c", config),
        2,
        "model.json",
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml", "model.json"]


def test_the_model_is_checked_even_when_no_scene_gets_a_grasp(tmp_path, plane):
    (tmp_path / "model.json").write_text("[]")
    assert_fails(
        cli(
            "detect",
            plane,
            "-o",
            tmp_path / "g.json",
            "--orientation-model",
            tmp_path / "model.json",
        ),
        2,
        "model.json",
    )


def test_an_output_folder_that_cannot_be_made_is_found_before_the_heavy_imports(tmp_path):
    setup = (
        "import atexit, sys\natexit.register(lambda: print(sorted(m for m in "
        "('open3d', 'topgrasp.registry', 'numpy') if m in sys.modules)))"
    )
    (tmp_path / "f").write_text("")
    done = command.run(
        setup, "detect", SEED_WORLD, "-o", tmp_path / "f" / "no" / "g.json", timeout=60
    )
    assert done.returncode == 2 and "is a file, not a directory" in done.stderr
    assert done.stdout.strip() == "[]"  # none of them imported


def test_a_missing_scene_fails_before_the_heavy_imports_and_the_others_go_on(tmp_path):
    setup = (
        "import atexit, sys\natexit.register(lambda: print(sorted(m for m in "
        "('open3d', 'topgrasp.registry', 'numpy') if m in sys.modules)))"
    )
    alone = command.run(setup, "detect", tmp_path / "gone.ply", "-q", timeout=60)
    assert (
        alone.returncode == 1
        and alone.stderr == f"topgrasp: {tmp_path / 'gone.ply'}: no such file\n"
    )
    assert alone.stdout.strip() == "[]"  # none of them imported
    out = tmp_path / "out"
    both = command.run(setup, "detect", tmp_path / "gone.ply", SEED_WORLD, "-o", f"{out}/", "-q")
    assert both.returncode == 1 and "gone.ply: no such file" in both.stderr
    assert (out / "seed_world.grasps.json").is_file()


# ----------------------------------------------------------------------------- learn


def one_grasp_set(folder: Path) -> Path:
    assert cli("learn", "generate", folder, "--grasps", "1").exit_code == 0
    return folder


def test_cross_validation_on_one_grasp_names_the_labels(tmp_path):
    data = one_grasp_set(tmp_path / "one")
    for args in (["learn", "cv", data], ["learn", "table", data]):
        assert_fails(cli(*args), 1, str(data / "labels.json"), "at least 2")


def test_generate_never_replaces_what_is_there_without_force(tmp_path):
    afile = tmp_path / "afile"
    afile.write_bytes(PRECIOUS)
    assert_fails(cli("learn", "generate", afile, "--grasps", "1"), 2, "afile", "is a file")
    assert afile.read_bytes() == PRECIOUS
    data = one_grasp_set(tmp_path / "set")
    before = files_in(data)
    assert_fails(cli("learn", "generate", data, "--grasps", "2"), 2, "labels.json", "--force")
    assert files_in(data) == before
    assert cli("learn", "generate", data, "--grasps", "2", "--force").exit_code == 0
    assert json.loads((data / "labels.json").read_text())["generator"]["n_grasps"] == 2
    assert sorted(files_in(data)) == ["labels.json", "scene_00.ply"]


# ----------------------------------------------------------------------------- usage errors


COMMANDS = [
    ["detect", "x.ply"],
    ["eval", "x"],
    ["stage", "crop", "x.ply", "-o", "y.ply"],
    ["view", "x.json"],
    ["synth"],
    ["stages", "list"],
    ["stages", "show", "hull"],
    ["config", "show"],
    ["config", "validate", "c.yaml"],
    ["learn", "cv", "d"],
    ["learn", "table", "d"],
    ["learn", "train", "d", "-o", "m.json"],
    ["learn", "generate", "d"],
]


@pytest.mark.parametrize("args", COMMANDS, ids=lambda a: " ".join(a[:2]))
def test_a_usage_error_is_one_line(args):
    words = [
        a
        for a in args
        if a
        in (
            "detect",
            "eval",
            "stage",
            "view",
            "synth",
            "stages",
            "list",
            "show",
            "config",
            "validate",
            "learn",
            "cv",
            "table",
            "train",
            "generate",
        )
    ]
    line = assert_fails(cli(*args, "--frobnicate"), 2, "no such option: --frobnicate")
    assert line.endswith(f"(see 'topgrasp {' '.join(words)} --help')"), line


def test_a_file_name_that_looks_like_an_option_gets_a_hint():
    line = assert_fails(cli("detect", "-dash.ply"), 2, "no such option: -d")
    assert "topgrasp detect -- -dash.ply" in line
    for args, words in (
        (["detect"], "missing argument"),
        (["frobnicate"], "no such command 'frobnicate'"),
        (["eval", "d", "--workers", "x"], "'--workers'"),
        (["detect", "x.ply", "-o"], "requires an argument"),
    ):
        assert_fails(cli(*args), 2, words)


def test_help_is_still_the_full_help():
    result = cli("detect", "--help")
    assert result.exit_code == 0 and "Usage:" in result.stdout and "--output" in result.stdout
    # Click's plain layout (Typer's rich boxes cost 80 ms of a 90 ms --help: issue 13)
    assert "Arguments:" in result.stdout and "Options:" in result.stdout
    for option in ("--config", "--preset", "--set", "--format", "--viz", "--quiet", "--debug"):
        assert option in result.stdout
    learn = cli("learn", "generate", "--help")  # made late, outside the app (LearnGroup)
    assert "Options:" in learn.stdout and "╭" not in learn.stdout


# ----------------------------------------------------------------------------- warnings


def table_stage_that(does: str) -> str:
    """Setup code for `command.argv`: the table stage does `does` (Python, one line) first."""
    return f"""
import dataclasses, warnings
import numpy as np
import topgrasp.registry as registry
info = registry.STAGES['table']
def table(scene, cfg, ctx):
    {does}
    return info.run(scene, cfg, ctx)
registry.STAGES['table'] = dataclasses.replace(info, run=table)
"""


NUMERIC_WARNING = table_stage_that("np.float64(1e308) * 10  # RuntimeWarning: overflow")
OTHER_WARNING = table_stage_that(
    "warnings.warn('old API', DeprecationWarning); warnings.warn('something', UserWarning)"
)


def test_a_numeric_warning_is_an_error_naming_the_scene(tmp_path, plane):
    done = command.run(NUMERIC_WARNING, "detect", plane, "-o", tmp_path / "g.json", "-q")
    assert done.returncode == 1, done.stderr
    assert done.stderr.splitlines() == [
        (
            f"topgrasp: {plane}: internal error: RuntimeWarning: overflow encountered in "
            f"scalar multiply (run with --debug)"
        )
    ]
    assert list(tmp_path.iterdir()) == []


def test_other_warnings_never_reach_stderr(tmp_path, plane):
    done = command.run(OTHER_WARNING, "detect", plane, "-o", tmp_path / "g.json", "-q")
    assert done.returncode == 3 and done.stderr == ""
    shown = command.run(
        OTHER_WARNING, "detect", plane, "-o", tmp_path / "g.json", "-q", PYTHONWARNINGS="default"
    )
    assert "DeprecationWarning: old API" in shown.stderr  # a developer can still see them
