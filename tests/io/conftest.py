"""The documents the io tests read: the seed world's sample run through the pipeline once per
session, with the default (antipodal) grasps and with the seed report's."""

from __future__ import annotations

import pytest

from tests.helpers import SAMPLES
from topgrasp.config import resolve
from topgrasp.io.results import scene_document
from topgrasp.pipeline import detect

SEED_WORLD = SAMPLES / "seed_world.ply"


def _run(overrides=()):
    config = resolve(None, list(overrides))
    scene = detect(SEED_WORLD, config)
    return scene, config.as_dict(), scene_document(scene, config.as_dict())


@pytest.fixture(scope="session")
def antipodal():
    """(scene, config dict, grasps document): three objects, two with grasps."""
    return _run()


@pytest.fixture(scope="session")
def seed_grasps():
    return _run(["grasp.method=seed"])
