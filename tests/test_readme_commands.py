"""Every `topgrasp` command in the README's shell blocks runs as written.

They run in the README's order (later ones read what earlier ones wrote, as a reader typing
them would), twice: in a folder of a user's own outside the checkout, with copies of
`data/samples` and `configs/`, and inside a copy of the checkout (its tracked files: so that
`topgrasp synth -o data/samples` never writes into this one). The files the README calls
`scene.ply`, `scans/`, `my.yaml`, `dataset/` ... are made there first. `make` lines are
what CI runs; a command reading `../shared` is skipped without it.
"""

from __future__ import annotations

import glob
import os
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cli.main import app
from topgrasp.io.clouds import read_cloud

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
# Exit codes a command may end with and still have run as written: 3 says some scene got no
# grasp (the samples' banana world has an object too low for any), not that it failed.
RAN = (0, 3)


def readme_commands() -> list[str]:
    """The `topgrasp ...` lines of the README's ```sh blocks, comments cut, in order."""
    text = (ROOT / "README.md").read_text()
    lines = []
    for block in re.findall(r"```sh\n(.*?)```", text, re.S):
        for line in block.splitlines():
            line = re.split(r"\s#", line)[0].strip()
            if line.startswith("topgrasp "):
                lines.append(line)
    return lines


def checkout_copy(root: Path) -> None:
    """The checkout's tracked files (a symlink stays a symlink, as a clone has it)."""
    tracked = (
        subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True)
        .stdout.decode()
        .split("\0")
    )
    for name in filter(None, tracked):
        source, target = ROOT / name, root / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if source.is_symlink():
            target.symlink_to(os.readlink(source))
        elif source.is_file():  # not deleted in the working tree
            shutil.copy2(source, target)


def users_folder(root: Path, inside: bool) -> None:
    """The files the README's commands name, as a user would have them, in a copy of the
    checkout (`inside`) or in a folder of the user's own."""
    import open3d as o3d

    if inside:
        checkout_copy(root)
    else:
        shutil.copytree(ROOT / "data", root / "data")
        shutil.copytree(ROOT / "configs", root / "configs", symlinks=False)
    scene = ROOT / "data" / "samples" / "seed_world.ply"
    shutil.copy(scene, root / "scene.ply")
    # its ground truth, which topgrasp synth writes beside every scene: what `sim` tries on
    shutil.copy(scene.with_name("seed_world.gt.json"), root / "scene.gt.json")
    cloud = read_cloud(scene).cloud
    finite = np.isfinite(cloud.points).all(axis=1)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud.points[finite]))
    o3d.io.write_point_cloud(str(root / "scene.pcd"), pcd)
    (root / "scans").mkdir()
    for name in ("a.pcd", "b.pcd"):
        shutil.copy(root / "scene.pcd", root / "scans" / name)
    (root / "moved").mkdir()
    shutil.copy(root / "scene.pcd", root / "moved" / "scene.pcd")
    (root / "my.yaml").write_text("table: {planes: 2}\n")
    # the robot's base where the sensor is (a real one comes from the robot's calibration)
    (root / "robot.yaml").write_text(
        "robot: {sensor_to_robot: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}\n"
    )
    (root / "dataset").mkdir()
    for suffix in (".ply", ".gt.json"):
        shutil.copy(ROOT / "data" / "samples" / f"seed_world{suffix}", root / "dataset")


def test_the_readme_has_the_commands_it_shows():
    commands = readme_commands()
    assert len(commands) > 25
    assert any(c.startswith("topgrasp detect") for c in commands)


@pytest.mark.parametrize("where", ["outside the checkout", "inside the checkout"])
def test_every_readme_command_runs_as_written(tmp_path, monkeypatch, where):
    home = tmp_path / "work"  # with the shared data beside it, as the checkout has it
    home.mkdir()
    if SHARED.exists():
        (tmp_path / "shared").symlink_to(SHARED)
    users_folder(home, inside=where.startswith("inside"))
    monkeypatch.chdir(home)
    runner = CliRunner()
    for line in readme_commands():
        if "../shared" in line and not SHARED.exists():
            continue
        words, stdin = shlex.split(line)[1:], None
        if "<" in words:  # the shell's redirection: the file on stdin
            stdin = Path(words[words.index("<") + 1]).read_bytes()
            words = words[: words.index("<")]
        args = []
        for word in words:
            args += sorted(glob.glob(word)) if "*" in word else [word]
        first_input = next((a for a in args[2:3] if a.endswith(".ply")), None)
        if args[:1] == ["stage"] and first_input and not Path(first_input).exists():
            _run_stages_up_to(runner, args[1], first_input)
        if args[:2] == ["eval", "--compare"]:
            _eval_into(runner, Path(args[2]).parent)
        result = runner.invoke(app, args, input=stdin)
        assert result.exit_code in RAN, (line, result.exit_code, result.stderr)


def _run_stages_up_to(runner, stage: str, wanted: str) -> None:
    """`wanted`, the stage file the README's elided stages (`...`) would have written: the
    stages before `stage`, run on scene.ply."""
    from topgrasp.pipeline import stages_before

    names = stages_before(stage)
    path = "scene.ply"
    for name in names:
        out = wanted if name == names[-1] else f"before-{stage}-{name}.ply"
        done = runner.invoke(app, ["stage", name, path, "-o", out])
        assert done.exit_code in RAN, (name, done.stderr)
        path = out


def _eval_into(runner, folder: Path) -> None:
    """An earlier eval's report, which `eval --compare` reads."""
    if not (folder / "report.json").exists():
        done = runner.invoke(app, ["eval", "dataset/", "-o", str(folder)])
        assert done.exit_code in RAN, done.stderr
