"""A stage file whose header and columns disagree is an InputError naming it, never a
warning or a traceback (issue 10; found by fuzzing the stage-file reader)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from topgrasp.errors import InputError
from topgrasp.io.clouds import read_cloud, write_cloud
from topgrasp.io.scene_file import MARKER, load_scene

# fuzz/make_seeds.py's tiny scene after `quality`: one object with a top surface
QUALITY = Path(__file__).resolve().parents[2] / "fuzz" / "corpus" / "stage" / "quality.ply"


def edited(tmp_path: Path, doc_edit=None, columns_edit=None) -> Path:
    loaded = read_cloud(QUALITY, allow_empty=True)
    doc = json.loads(loaded.comments[0][len(MARKER) :])
    columns = dict(loaded.columns)
    if doc_edit:
        doc_edit(doc)
    if columns_edit:
        columns_edit(columns)
    path = tmp_path / "edited.ply"
    write_cloud(path, loaded.cloud, columns, [MARKER + json.dumps(doc, separators=(",", ":"))])
    return path


def test_the_seed_is_a_scene_with_a_top_surface():
    scene = load_scene(QUALITY)
    assert len(scene.objects) == 1 and scene.objects[0].top is not None


def zero_top(columns):
    columns["top"] = np.zeros_like(columns["top"])


def top(doc):
    return doc["objects"][0]["top_surface"]


@pytest.mark.parametrize(
    "doc_edit, columns_edit, words",
    [
        (None, zero_top, "object 0's top surface has no points in the file's 'top' column"),
        (
            lambda d: d["objects"][0].update(n_points=5),
            None,
            "points in the file's 'object' column, its document says 5",
        ),
        (
            lambda d: top(d).update(normal=[0.0, 0.0, 0.0]),
            None,
            "object 0's top surface's normal [0.0, 0.0, 0.0] is not a unit vector",
        ),
        (lambda d: top(d).update(offset=1e300), None, "offset or frame is beyond +-1e+06"),
        (
            lambda d: d["table"].update(normal=[0.0, 2.0, 0.0]),
            None,
            "the table's normal [0.0, 2.0, 0.0] is not a unit vector",
        ),
        (lambda d: d["table"].update(normal=[1e308, 1e308, 0.0]), None, "is not a unit vector"),
        (
            lambda d: d.update(table=None),
            None,
            "object 0 has a top surface, but the scene no table",
        ),
    ],
)
def test_inconsistent_stage_files_are_refused(tmp_path, recwarn, doc_edit, columns_edit, words):
    path = edited(tmp_path, doc_edit, columns_edit)
    with pytest.raises(InputError) as e:
        load_scene(path)
    message = str(e.value)
    assert message.startswith(f"{path}: not a readable topgrasp stage file") and words in message
    assert len(recwarn) == 0, [str(w.message) for w in recwarn]
