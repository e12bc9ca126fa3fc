"""The physics study: each kept grasp and each check's rejects tried, and the numbers drawn
from them."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

pytest.importorskip("mujoco")

from topgrasp.algorithms.grasps import CHECKS  # noqa: E402
from topgrasp.config import resolve  # noqa: E402
from topgrasp.sim import study  # noqa: E402
from topgrasp.sim.results import roc_auc  # noqa: E402
from topgrasp.synth import write_failure_modes  # noqa: E402


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    folder = tmp_path_factory.mktemp("study")
    written = write_failure_modes(folder, seeds=range(1), kinds=["low_flat"])
    scan = next(p for p in written if p.suffix == ".ply")
    return study.study_scene(scan, resolve(), per_check=2)


def test_every_kept_grasp_and_the_best_rejects_of_each_check_are_tried(rows):
    groups = {r["group"] for r in rows}
    assert "kept" in groups and groups <= {"kept", *CHECKS}
    kept = [r for r in rows if r["group"] == "kept"]
    assert {r["rank"] for r in kept} == {0, 1}
    per_object = {}
    for r in rows:
        if r["group"] != "kept":
            per_object.setdefault((r["object"], r["group"]), []).append(r)
    assert all(len(v) <= 2 for v in per_object.values())
    # the plane's closure rejects are the ones scored below zero, and only they
    assert all((r["score"] < 0) == (r["group"] == "closure_plane") for r in rows)


def test_the_numbers_count_the_rows(rows):
    numbers = study.tables(rows)
    kept = [r for r in rows if r["group"] == "kept"]
    assert numbers["all"]["n"] == len(kept)
    assert numbers["top1"]["n"] == sum(r["rank"] == 0 for r in kept)
    assert sum(v["n"] for v in numbers["rejected"].values()) == len(rows) - len(kept)
    assert sum(numbers["let_through"].values()) == sum(not r["held"] for r in kept)
    text = study.markdown(numbers)
    assert "| kind | top-1 held | all kept held | AUC |" in text


def test_roc_auc_is_the_share_of_positive_negative_pairs_ranked_right():
    rng = np.random.default_rng(3)
    scores = rng.integers(0, 5, 40).astype(float)  # ties on purpose
    held = rng.random(40) < 0.5
    pairs = list(itertools.product(scores[held], scores[~held]))
    expected = np.mean([1.0 if p > n else 0.5 if p == n else 0.0 for p, n in pairs])
    assert roc_auc(scores, held) == pytest.approx(expected, rel=1e-12)
    assert roc_auc(scores, np.ones(40, bool)) is None
