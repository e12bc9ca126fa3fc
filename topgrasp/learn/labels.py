"""Labelled grasps on disk: the format and its loader (`generate` writes a set of them).


Format (schema ``topgrasp.grasp_labels``, version 1)
----------------------------------------------------

A labelled-grasp data set is a folder holding ``labels.json`` and one point cloud per scene
(PLY or PCD, anything ``topgrasp.io.clouds.read_cloud`` reads; NaN points are allowed and
ignored). ``labels.json`` lists the scenes; each scene names its cloud file (a path relative
to the folder) and lists its grasps. A grasp is a grasp **point** (x, y, z) and its **label**:
the direction between the gripper's fingertips when the gripper holds the object at that
point, i.e. the closing direction. Labels are sign-free (``label`` and ``-label`` mean the
same grasp) and need not be unit length (the loader normalises them). Every vector is in the
frame of its scene's cloud (``"frame": "cloud"``), in metres. A scene may also give
``robot_base``, the position of the arm's base in the cloud's frame (needed for anything
that depends on the distance from the arm, such as the paper's 0.35 m reach boundary, or to
orient features towards the base without reading the label), and ``up``, the world's up
direction (the table's normal, any length) in the cloud's frame. A grasp may name its
``object`` and its object's ``kind`` (free text; the generated set uses ``cup``, ``plate``
and ``block``). Grasp points must lie on the cloud: within 2 cm of one of its points. The
JSON Schema is ``topgrasp/schemas/grasp_labels.schema.json``::

    {"schema": "topgrasp.grasp_labels", "version": 1, "frame": "cloud", "units": "metres",
     "scenes": [
       {"name": "kitchen_1", "cloud": "kitchen_1.ply",
        "robot_base": [0.1, 0.4, 0.9], "up": [0.0, -0.7, -0.7],
        "grasps": [
          {"point": [0.02, 0.11, 0.83], "label": [1.0, 0.0, 0.0],
           "object": "red mug", "kind": "cup"}]}]}

Only ``schema``, ``version``, ``frame``, ``scenes``, and per scene ``cloud`` and ``grasps``,
and per grasp ``point`` and ``label`` are required. Unknown fields are refused (a typo such as
``robotbase`` must not pass silently), except the free-text ``comment`` at every level. The
top-level ``generator`` and per-grasp ``synthetic`` objects are written by `generate`: the
noiseless label, the label noise and the grasp type behind each generated label.

`load_dataset` reads and checks such a folder and returns a `Dataset`; every problem is an
`InputError` whose one-line message names the file and the field (``labels.json:
scenes[2].grasps[4].label: ...``). `topgrasp.learn.generate` writes a synthetic set in this
format (the shipped one is ``data/samples/grasp_labels``, ``generate(folder, seed=0)``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from topgrasp.errors import InputError
from topgrasp.io.jsonfile import read_json
from topgrasp.io.limits import MAX_COORDINATE

SCHEMA = "topgrasp.grasp_labels"
VERSION = 1
LABELS_FILE = "labels.json"
CLOUD_EXTENSIONS = (".ply", ".pcd")

#: A grasp point farther than this from every point of its cloud is refused (metres).
MAX_POINT_GAP = 0.02

_TOP_FIELDS = {"schema", "version", "frame", "units", "scenes", "generator", "comment"}
_SCENE_FIELDS = {"name", "cloud", "robot_base", "up", "grasps", "comment"}
_GRASP_FIELDS = {"point", "label", "object", "kind", "synthetic", "comment"}
_SYNTHETIC_FIELDS = {"exact_label", "noise_deg", "grasp", "approach", "distance"}


@dataclass(frozen=True, eq=False)
class Dataset:
    """A loaded labelled-grasp folder.

    folder       : the folder read
    scene_names  : (S,) names of the scenes, in file order
    cloud_files  : (S,) the cloud file of each scene
    clouds       : (S,) the finite points of each scene's cloud, (N_s, 3) float64, metres
    robot_base   : (S, 3) float64, the arm's base per scene in its cloud's frame; a NaN row
                   where the scene does not give it
    up           : (S, 3) float64 unit, the world's up direction per scene (NaN: not given)
    points       : (m, 3) float64, the grasp points, each in its scene's cloud frame
    labels       : (m, 3) float64 unit, the closing directions (sign as given)
    scene        : (m,) int64, the scene (index into the per-scene fields) of each grasp
    objects, kinds : (m,) object name and kind of each grasp, None where not given
    exact_labels : (m, 3) float64 unit noiseless labels when every grasp has a `synthetic`
                   field (a generated set), else None
    """

    folder: Path
    scene_names: tuple[str, ...]
    cloud_files: tuple[Path, ...]
    clouds: tuple[np.ndarray, ...]
    robot_base: np.ndarray
    up: np.ndarray
    points: np.ndarray
    labels: np.ndarray
    scene: np.ndarray
    objects: tuple[str | None, ...]
    kinds: tuple[str | None, ...]
    exact_labels: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.points)

    def distances(self) -> np.ndarray:
        """(m,) distance of each grasp point from its scene's robot base (NaN: base unknown)."""
        return np.linalg.norm(self.points - self.robot_base[self.scene], axis=1)

    def cloud_of(self, i: int) -> np.ndarray:
        """The (N, 3) cloud grasp i lies on."""
        return self.clouds[int(self.scene[i])]


# ----------------------------------------------------------------------------- loading


class _Doc:
    """Checks of one labels.json; every failure is an InputError naming file and field."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, field: str, message: str) -> InputError:
        where = f"{self.path}: {field}: " if field else f"{self.path}: "
        return InputError(where + message)

    def obj(self, value: Any, field: str, allowed: set[str], required: tuple[str, ...]) -> dict:
        if not isinstance(value, dict):
            raise self.fail(field, f"must be a JSON object, got {_kind(value)}")
        for key in required:
            if key not in value:
                raise self.fail(field, f"missing required field '{key}'")
        unknown = sorted(set(value) - allowed)
        if unknown:
            raise self.fail(
                field, f"unknown field '{unknown[0]}' (allowed: {', '.join(sorted(allowed))})"
            )
        if "comment" in value and not isinstance(value["comment"], str):
            raise self.fail(
                f"{field}.comment" if field else "comment",
                f"must be a string, got {_show(value['comment'])}",
            )
        return value

    def text(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(field, f"must be a non-empty string, got {_show(value)}")
        return value

    def vec3(self, value: Any, field: str, nonzero: bool = False) -> np.ndarray:
        # within the clouds' coordinate bound: a label of 1e308 has no norm (it overflows)
        what = "a finite non-zero 3-vector" if nonzero else "a finite 3-vector"
        ok = (
            isinstance(value, list)
            and len(value) == 3
            and all(
                isinstance(c, (int, float)) and not isinstance(c, bool) and abs(c) <= MAX_COORDINATE
                for c in value
            )
        )
        v = np.array(value, dtype=float) if ok else None
        if v is None or (nonzero and not np.linalg.norm(v) > 1e-12):
            raise self.fail(
                field, f"must be {what} [x, y, z] within +-{MAX_COORDINATE:.0e}, got {_show(value)}"
            )
        return v


def _kind(value: Any) -> str:
    return {
        dict: "an object",
        list: "a list",
        str: "a string",
        bool: "a boolean",
        type(None): "null",
        int: "a number",
        float: "a number",
    }.get(type(value), "?")


def _show(value: Any, limit: int = 60) -> str:
    s = json.dumps(value) if not isinstance(value, float) or math.isfinite(value) else str(value)
    return s if len(s) <= limit else s[: limit - 3] + "..."


def load_dataset(folder: str | Path) -> Dataset:
    """Read and check a labelled-grasp folder (see the module docstring for the format).

    Raises InputError (one line naming the file and the field) for: a missing folder or
    labels.json, invalid JSON, a wrong schema / version / frame / units, missing or unknown
    fields, scene clouds that are missing, not PLY / PCD, unreadable or without finite
    points, repeated scene names, grasp points or labels that are not finite 3-vectors (a
    label must also be non-zero), and grasp points farther than 2 cm from every cloud point.
    """
    from topgrasp.io.clouds import read_cloud

    folder = Path(folder)
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "no such folder"
        raise InputError(
            f"{folder}: {what} (a grasp-label folder holds {LABELS_FILE} and the scenes' clouds)"
        )
    path = folder / LABELS_FILE
    if not path.is_file():
        raise InputError(f"{path}: no such file (a grasp-label folder needs {LABELS_FILE})")
    raw = read_json(path)

    doc = _Doc(path)
    top = doc.obj(raw, "", _TOP_FIELDS, ("schema", "version", "frame", "scenes"))
    if top["schema"] != SCHEMA:
        raise doc.fail("schema", f"expected '{SCHEMA}', got {_show(top['schema'])}")
    if top["version"] != VERSION or isinstance(top["version"], bool):
        raise doc.fail(
            "version",
            f"expected {VERSION}, got {_show(top['version'])} (this topgrasp reads version 1)",
        )
    if top["frame"] != "cloud":
        raise doc.fail(
            "frame",
            f"expected 'cloud' (vectors in each scene cloud's frame), got {_show(top['frame'])}",
        )
    if "units" in top and top["units"] != "metres":
        raise doc.fail("units", f"expected 'metres', got {_show(top['units'])}")
    if "generator" in top and not isinstance(top["generator"], dict):
        raise doc.fail("generator", f"must be a JSON object, got {_kind(top['generator'])}")
    scenes = top["scenes"]
    if not isinstance(scenes, list) or not scenes:
        raise doc.fail("scenes", f"must be a non-empty list of scenes, got {_show(scenes)}")

    names: list[str] = []
    files: list[Path] = []
    clouds: list[np.ndarray] = []
    bases, ups = [], []
    points, labels, scene_of, objects, kinds, exact = [], [], [], [], [], []
    read: dict[Path, np.ndarray] = {}
    for i, sc in enumerate(scenes):
        f = f"scenes[{i}]"
        doc.obj(sc, f, _SCENE_FIELDS, ("cloud", "grasps"))
        rel = doc.text(sc["cloud"], f + ".cloud")
        cloud_path = folder / rel
        if cloud_path.suffix.lower() not in CLOUD_EXTENSIONS:
            raise doc.fail(
                f + ".cloud",
                f"'{rel}' is not a PLY or PCD file (supported: {', '.join(CLOUD_EXTENSIONS)})",
            )
        if not cloud_path.is_file():
            raise doc.fail(f + ".cloud", f"no such file '{cloud_path}'")
        name = doc.text(sc["name"], f + ".name") if "name" in sc else Path(rel).stem
        if name in names:
            raise doc.fail(f + ".name", f"'{name}' repeats scenes[{names.index(name)}]'s name")
        if cloud_path not in read:
            pts = read_cloud(cloud_path).cloud.points
            pts = pts[np.isfinite(pts).all(axis=1)]
            if not len(pts):
                raise InputError(f"{cloud_path}: no finite points (the cloud of {f} in {path})")
            read[cloud_path] = pts
        pts = read[cloud_path]
        base = doc.vec3(sc["robot_base"], f + ".robot_base") if "robot_base" in sc else None
        up = doc.vec3(sc["up"], f + ".up", nonzero=True) if "up" in sc else None
        grasps = sc["grasps"]
        if not isinstance(grasps, list) or not grasps:
            raise doc.fail(
                f + ".grasps", f"must be a non-empty list of grasps, got {_show(grasps)}"
            )
        scene_points = []
        for j, g in enumerate(grasps):
            gf = f"{f}.grasps[{j}]"
            doc.obj(g, gf, _GRASP_FIELDS, ("point", "label"))
            scene_points.append(doc.vec3(g["point"], gf + ".point"))
            label = doc.vec3(g["label"], gf + ".label", nonzero=True)
            labels.append(label / np.linalg.norm(label))
            objects.append(doc.text(g["object"], gf + ".object") if "object" in g else None)
            kinds.append(doc.text(g["kind"], gf + ".kind") if "kind" in g else None)
            exact.append(
                _synthetic(doc, g["synthetic"], gf + ".synthetic") if "synthetic" in g else None
            )
        gap, _ = cKDTree(pts).query(np.array(scene_points))
        far = np.flatnonzero(~(gap <= MAX_POINT_GAP))
        if len(far):
            j = int(far[0])
            raise doc.fail(
                f"{f}.grasps[{j}].point",
                f"{gap[j]:.3f} m from the nearest point of {cloud_path.name} "
                f"(at most {MAX_POINT_GAP} m: a grasp point lies on its cloud)",
            )
        names.append(name)
        files.append(cloud_path)
        clouds.append(pts)
        bases.append(base if base is not None else np.full(3, np.nan))
        ups.append(up / np.linalg.norm(up) if up is not None else np.full(3, np.nan))
        points += scene_points
        scene_of += [i] * len(grasps)

    exact_labels = None
    if all(e is not None for e in exact):
        exact_labels = np.array(exact, dtype=float).reshape(-1, 3)
    return Dataset(
        folder=folder,
        scene_names=tuple(names),
        cloud_files=tuple(files),
        clouds=tuple(clouds),
        robot_base=np.array(bases, float).reshape(-1, 3),
        up=np.array(ups, float).reshape(-1, 3),
        points=np.array(points, float).reshape(-1, 3),
        labels=np.array(labels, float).reshape(-1, 3),
        scene=np.array(scene_of, np.int64),
        objects=tuple(objects),
        kinds=tuple(kinds),
        exact_labels=exact_labels,
    )


def _synthetic(doc: _Doc, value: Any, field: str) -> np.ndarray:
    """The unit noiseless label of a generated grasp's `synthetic` field."""
    doc.obj(value, field, _SYNTHETIC_FIELDS, ("exact_label",))
    v = doc.vec3(value["exact_label"], field + ".exact_label", nonzero=True)
    return v / np.linalg.norm(v)
