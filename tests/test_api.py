"""The Python API (`topgrasp.detect`): the CLI's document, from a file or from an array."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import topgrasp
from cli.main import app
from tests import command
from topgrasp.errors import ConfigError, InputError
from topgrasp.io.clouds import read_cloud

ROOT = Path(__file__).resolve().parents[1]
SEED_WORLD = ROOT / "data" / "samples" / "seed_world.ply"
EXAMPLE = ROOT / "docs" / "examples" / "api.py"


def _untimed(doc):
    return {k: v for k, v in doc.items() if k not in ("timings", "total_seconds")}


@pytest.fixture(scope="module")
def from_file():
    return topgrasp.detect(str(SEED_WORLD))


def test_the_document_is_the_one_the_cli_writes(tmp_path, from_file):
    out = tmp_path / "g.json"
    done = CliRunner().invoke(app, ["detect", str(SEED_WORLD), "-o", str(out), "-q"])
    assert done.exit_code == 0, done.stderr
    assert _untimed(from_file) == _untimed(json.loads(out.read_text()))
    assert [t["stage"] for t in from_file["timings"]][0] == "load"


def test_an_array_gives_the_files_grasps(from_file):
    cloud = read_cloud(SEED_WORLD).cloud
    grid = cloud.points.reshape(cloud.height, cloud.width, 3)
    doc = topgrasp.detect(grid)  # organized, NaN pixels and all
    assert doc["input"]["path"] == "<array>" and doc["input"]["format"] == "array"
    assert (doc["input"]["width"], doc["input"]["height"]) == (cloud.width, cloud.height)
    assert doc["input"]["n_points"] == len(cloud)
    strip = lambda d: [(o["rows"], [g["pose"] for g in o["grasps"]]) for o in d["objects"]]
    assert strip(doc) == strip(from_file)  # rows are the array's, here the file's rows
    flat = topgrasp.detect(cloud.points.tolist(), colors=np.zeros((len(cloud), 3), int))
    assert flat["input"]["fields"][-3:] == ["red", "green", "blue"]
    assert flat["input"]["sha256"] != doc["input"]["sha256"]


def test_config_and_overrides(from_file):
    wide = {"gripper": {"max_opening": 0.2}}
    as_mapping = topgrasp.detect(SEED_WORLD, config=wide, overrides=["seed=3"])
    assert as_mapping["config"]["gripper"]["max_opening"] == 0.2
    assert as_mapping["config"]["seed"] == 3 and wide == {"gripper": {"max_opening": 0.2}}
    as_dict = topgrasp.detect(
        SEED_WORLD, config=ROOT / "configs" / "seed-pcl.yaml", overrides={"hull.radius": 0.05}
    )
    assert as_dict["config"]["hull"]["radius"] == 0.05
    assert as_dict["config"]["grasp"]["method"] == "seed"
    with pytest.raises(ConfigError, match="stage 'hull': 'alpha'"):
        topgrasp.detect(SEED_WORLD, overrides={"hull.alpha": -1})
    with pytest.raises(ConfigError, match="overrides: 'alpha'"):
        topgrasp.detect(SEED_WORLD, overrides={"alpha": 1})


@pytest.mark.parametrize(
    "points, colors, message",
    [
        (np.zeros((4, 2)), None, r"\(N, 3\) or \(H, W, 3\).*shape \(4, 2\)"),
        (np.full((4, 3), np.nan), None, "no finite points"),
        ([["a", "b", "c"]], None, "must be numbers"),
        (np.zeros((4, 3)), np.zeros((3, 3), int), "one \\(r, g, b\\) per point"),
        (np.zeros((4, 3)), np.full((4, 3), 0.5), "integers 0 to 255"),
    ],
)
def test_bad_arrays_are_one_line_input_errors(points, colors, message):
    with pytest.raises(InputError, match=message) as e:
        topgrasp.detect(points, colors=colors)
    assert str(e.value).startswith("<array>: ") and "\n" not in str(e.value)


def test_import_topgrasp_stays_light():
    """`import topgrasp` (the CLI does it for --help) loads neither numpy nor the stages."""
    code = (
        "import sys, topgrasp; print(sorted(m for m in ('numpy', 'topgrasp.api', "
        "'topgrasp.registry') if m in sys.modules))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=command.env(),
        check=True,
    )
    assert done.stdout.strip() == "[]"
    with pytest.raises(AttributeError, match="no attribute 'detekt'"):
        topgrasp.detekt  # noqa: B018


def test_the_readme_example_runs():
    """docs/examples/api.py, and the README's copy of it once it has one."""
    done = subprocess.run(
        [sys.executable, str(EXAMPLE)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=command.env(),
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert re.search(r"^ok \d+ objects \d+ grasps$", done.stdout, re.M)
    readme = (ROOT / "README.md").read_text()
    if "docs/examples/api.py" in readme:
        block = readme.split("docs/examples/api.py", 1)[1].split("```python\n", 1)[1]
        assert block.split("```", 1)[0] in EXAMPLE.read_text()
