"""The eval tests' shared data set: two labelled scans in two categories and two bad files,
and its report (one serial run, shared by every test that only reads it)."""

import copy
import shutil
from pathlib import Path

import pytest

from topgrasp.config import resolve
from topgrasp.eval.runner import run_eval

SAMPLES = Path(__file__).resolve().parents[2] / "data" / "samples"


@pytest.fixture(scope="session")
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


@pytest.fixture(scope="session")
def mixed_report(mixed):
    """The default config's report over `mixed`; tests copy it before changing it."""
    return run_eval(mixed, resolve())


@pytest.fixture
def unscored_report(mixed_report):
    """The same scans as if none had ground truth: rows timed, nothing scored."""
    doc = copy.deepcopy(mixed_report)
    for row in doc["scans"]:
        row.pop("scores", None)
    doc.update(n_scored=0, summary={})
    return doc
