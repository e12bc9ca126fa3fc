"""Stage files: what `topgrasp stage NAME` writes and reads.

A stage file is an ordinary binary PLY (it opens in CloudCompare or MeshLab) of the working
cloud, with per-point columns `index` (row in the original file), `table` (1 = table inlier),
`object` (object id, -1 = none) and `top` (1 = in its object's top band), and the grasps
document of the scene so far in one header comment line. Everything else is rebuilt from
those, with the same functions the stages use, so results are bit-identical.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from topgrasp.algorithms.top_surface import top_surface
from topgrasp.errors import InputError
from topgrasp.io.clouds import read_cloud, write_cloud
from topgrasp.io.jsonfile import parse_json
from topgrasp.io.limits import quote
from topgrasp.io.results import (
    check_document,
    decode_rows,
    grasp_from,
    history_from,
    plane_from,
    polygon_from,
    rows_count,
    scene_document,
    source_from,
)
from topgrasp.model import Excluded, ObjectCluster, Scene, Source

MARKER = "topgrasp-scene "


def is_scene_file(path: str | Path) -> bool:
    """True when `path` is a PLY whose header carries a topgrasp scene."""
    try:
        with open(path, "rb") as f:
            if f.read(4) != b"ply\n":
                return False
            for raw in f:
                line = raw.decode("latin-1")
                if line.startswith("comment " + MARKER):
                    return True
                if line.startswith("end_header"):
                    return False
    except OSError:
        return False
    return False


def save_scene(path: str | Path, scene: Scene, config: dict) -> None:
    n = len(scene.cloud)
    table = np.zeros(n, np.uint8)
    obj_id = np.full(n, -1, np.int32)
    top = np.zeros(n, np.uint8)
    if scene.table is not None:
        table[scene.table.inliers] = 1
    for obj in scene.objects or ():
        obj_id[obj.index] = obj.id
        if obj.top is not None:
            top[obj.top.plane.inliers] = 1
    doc = json.dumps(scene_document(scene, config), separators=(",", ":"))
    write_cloud(
        path,
        scene.cloud,
        columns={"table": table, "object": obj_id, "top": top},
        comments=[MARKER + doc],
    )


def load_scene(path: str | Path) -> Scene:
    """The Scene a stage file holds; InputError naming the file when its header's document is
    not a valid grasps document (an edited header: NaN, a count that is a string, rows past
    the cloud) or does not fit the file's points."""
    loaded = read_cloud(path, allow_empty=True)
    docs = [c[len(MARKER) :] for c in loaded.comments if c.startswith(MARKER)]
    if not docs:
        raise InputError(
            f"{path}: not a readable topgrasp stage file (no '{MARKER.strip()}' header comment)"
        )
    doc = parse_json(docs[0], f"{path}: its header's document")
    check_document(doc, f"{path}: its header's document")
    try:
        return _scene(doc, loaded.cloud, loaded.columns)
    except (IndexError, KeyError, TypeError, ValueError) as e:
        raise InputError(
            f"{path}: not a readable topgrasp stage file ({type(e).__name__}: {quote(str(e), 200)})"
        ) from None


def _scene(doc, cloud, columns) -> Scene:
    table = None
    if doc["table"] is not None:
        table = plane_from(doc["table"], np.flatnonzero(columns["table"]))
    history = history_from(doc)
    objects = None
    if "cluster" in (run.name for run in history):
        objects = tuple(_object(d, cloud, columns, table) for d in doc["objects"])
    excluded = tuple(
        Excluded(_rows_in(cloud, e["rows"]), e["reason"]) for e in doc.get("excluded", ())
    )
    return Scene(
        source=source_from(doc),
        cloud=cloud,
        table=table,
        objects=objects,
        excluded=excluded,
        status=doc["status"],
        history=history,
        warnings=tuple(doc.get("warnings", ())),
        voxel_size=_voxel_size(doc, history),
    )


def _voxel_size(doc, history) -> float | None:
    """The scene's voxel_size: the document keeps it only in the config it ran with."""
    if "downsample" not in (run.name for run in history):
        return None
    down = doc["config"]["downsample"]
    return float(down["voxel_size"]) if down["enabled"] is True else None


def _rows_in(cloud, counts) -> np.ndarray:
    """The cloud rows of an excluded cluster's file `rows`: some of the cloud's own rows (the
    cluster was made of them), so never more than the cloud holds; ValueError otherwise."""
    n_rows = int(cloud.index.max()) + 1 if len(cloud) else 0
    if rows_count(counts, n_rows) > len(cloud):
        raise ValueError(f"an excluded cluster's rows are more than the cloud's {len(cloud)}")
    return np.flatnonzero(np.isin(cloud.index, decode_rows(counts, n_rows)))


def _object(d, cloud, columns, table) -> ObjectCluster:
    index = np.flatnonzero(columns["object"] == d["id"])
    if len(index) != d["n_points"]:
        raise ValueError(
            f"object {d['id']} has {len(index)} points in the file's 'object' "
            f"column, its document says {d['n_points']}"
        )
    obj = ObjectCluster(
        id=d["id"],
        index=index,
        status=d["status"],
        grasps=tuple(grasp_from(g) for g in d["grasps"]),
    )
    t = d["top_surface"]
    if t is None:
        return obj
    if table is None:
        raise ValueError(f"object {d['id']} has a top surface, but the scene no table")
    rows = index[columns["top"][index] == 1]
    if not len(rows):
        raise ValueError(f"object {d['id']}'s top surface has no points in the file's 'top' column")
    plane = plane_from(t, rows, f"object {d['id']}'s top surface")
    surface = top_surface(cloud.points[rows], rows, plane.normal, plane.offset, table)
    if t["outline"] is not None:
        surface = replace(surface, outline=polygon_from(t["outline"]))
    return replace(obj, top=surface)


def raw_scene(path: str | Path) -> Scene:
    """A scene that only knows its input file (the load stage reads it)."""
    return Scene(source=Source(path=str(path)))
