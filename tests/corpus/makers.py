"""Inputs that several corpus cases make: their make.py calls these, in the case's copy.

(The clouds come from tests/clouds.py.)
"""

from __future__ import annotations

import json
import os
from pathlib import Path


def one_grasp_set(samples: str, folder: str = "one") -> None:
    """The shipped labelled-grasp set cut to its first grasp, in `folder`: its labels.json,
    and its scene's cloud as shipped (linked, not copied)."""
    shipped = Path(samples) / "grasp_labels"
    doc = json.loads((shipped / "labels.json").read_text())
    scene = doc["scenes"][0]
    doc["scenes"] = [{**scene, "grasps": scene["grasps"][:1]}]
    os.mkdir(folder)
    Path(folder, "labels.json").write_text(json.dumps(doc, indent=1))
    os.symlink(shipped / scene["cloud"], Path(folder, scene["cloud"]))
