"""The readers that take a user's bytes, one function each, for fuzzing them.

Each target writes `data` where the reader expects a file and reads it the way a command
does; a user's mistake is an InputError or ConfigError (topgrasp's TopgraspError), and
anything else that escapes is a bug. The atheris scripts beside this file and the
hypothesis tests (tests/io/test_readers_property.py) call the same functions.
"""

from __future__ import annotations

import atexit
import shutil
import tempfile
from functools import cache
from pathlib import Path

import numpy as np

from topgrasp.errors import TopgraspError

#: What a reader may raise for a bad input.
EXPECTED = (TopgraspError,)

_FOLDER = Path(tempfile.mkdtemp(prefix="topgrasp-fuzz-"))  # one input file a target, reused
atexit.register(shutil.rmtree, _FOLDER, ignore_errors=True)


def _file(data: bytes, name: str) -> Path:
    path = _FOLDER / name
    path.write_bytes(data)
    return path


def ply(data: bytes) -> None:
    from topgrasp.io.clouds import read_cloud

    read_cloud(_file(data, "input.ply"), allow_empty=True)


def pcd(data: bytes) -> None:
    from topgrasp.io.clouds import read_cloud

    read_cloud(_file(data, "input.pcd"), allow_empty=True)


def grasps(data: bytes) -> None:
    """What `view` does with a grasps JSON, short of drawing it: read and check it, then
    label every point of its cloud (here a small fixed one) from its objects' rows."""
    from topgrasp.io.results import read_document
    from topgrasp.pipeline import document_scene
    from topgrasp.viz.labels import label_cloud

    doc = read_document(_file(data, "input.grasps.json"))
    label_cloud(*document_scene(doc, tiny_cloud()))


def config(data: bytes) -> None:
    """A YAML config as `--config` reads it; data starting with "--set " is instead the
    value of `--set table.distance_threshold=...` (the rest of its first line)."""
    from topgrasp.config import resolve

    if data.startswith(b"--set "):
        value = data[6:].split(b"\n", 1)[0].decode("utf-8", "replace")
        resolve(None, [f"table.distance_threshold={value}"])
    else:
        resolve(_file(data, "input.yaml"))


def stage(data: bytes) -> None:
    from topgrasp.io.scene_file import load_scene

    load_scene(_file(data, "input.ply"))


TARGETS = {"ply": ply, "pcd": pcd, "grasps": grasps, "config": config, "stage": stage}


@cache
def tiny_cloud():
    """A 16 x 16 organized grid of a table 1 m below the sensor with a 4 x 4 box on it."""
    from topgrasp.model import Cloud

    y, x = np.mgrid[0:16, 0:16] * 0.01
    z = np.full_like(x, 1.0)
    z[6:10, 6:10] = 0.95
    points = np.c_[x.ravel(), y.ravel(), z.ravel()]
    return Cloud(points=points, index=np.arange(256), width=16, height=16)
