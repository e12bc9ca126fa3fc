"""The command line's conventions (issue 11): presets that install with the package, output
folders made as needed, stdin and stdout, -q/-v, help texts and terminal tables."""

from __future__ import annotations

import subprocess
import tomllib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cli.main import app
from tests.command import ROOT, argv, env
from topgrasp.presets import FOLDER, presets


def cli(*args, **kwargs):
    return CliRunner().invoke(app, [str(a) for a in args], env={"COLUMNS": "200"}, **kwargs)


def topgrasp(*args, cwd, stdin=None):
    """The real command, as a process started in `cwd`."""
    return subprocess.run(argv() + [str(a) for a in args], cwd=cwd, env=env(), input=stdin,
                          capture_output=True, timeout=300)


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


@pytest.mark.parametrize("command", [["detect", "x.ply"], ["eval", "scans"],
                                     ["stage", "crop", "x.ply", "-o", "y.ply"],
                                     ["config", "show"]])
def test_every_command_with_config_takes_preset(command, tmp_path):
    result = cli(*command, "--preset", "nope")
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == ("topgrasp: --preset 'nope': no such preset; valid: "
                                     "default, seed-alphashape, seed-pcl (topgrasp config "
                                     "presets)")


def test_preset_and_config_together_is_a_usage_error():
    result = cli("config", "show", "--preset", "default", "-c", FOLDER / "default.yaml")
    assert result.exit_code == 2 and "give one of them" in result.stderr


def test_readme_config_path_outside_the_checkout_names_the_preset(tmp_path):
    done = topgrasp("config", "show", "-c", "configs/seed-pcl.yaml", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.decode().strip() == (
        "topgrasp: configs/seed-pcl.yaml: no such config file (the preset shipped with "
        "topgrasp: --preset seed-pcl)")
