"""The grasps document: a Scene as JSON (schema `topgrasp.grasps`), and back.

The same document is what `topgrasp detect` writes and what a stage file carries in its
header, so a scene run stage by stage ends in exactly the document `detect` writes.
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

import numpy as np

from topgrasp import __version__
from topgrasp.model import Grasp, ObjectCluster, Plane, Scene, Source, StageRun

SCHEMA = "topgrasp.grasps"
VERSION = 1


def schema(name: str = "grasps") -> dict[str, Any]:
    """A JSON Schema shipped in the package: "grasps" (this document) or "ground_truth"."""
    path = resources.files("topgrasp.schemas").joinpath(f"{name}.schema.json")
    return json.loads(path.read_text())


def scene_document(scene: Scene, config: dict[str, Any]) -> dict[str, Any]:
    """The grasps document of a scene; `config` is the resolved pipeline config."""
    return {
        "schema": SCHEMA,
        "version": VERSION,
        "generator": f"topgrasp {__version__}",
        "frame": "input",
        "units": "metres",
        "input": {
            "path": scene.source.path, "sha256": scene.source.sha256,
            "format": scene.source.format, "n_points": scene.source.n_points,
            "width": scene.source.width, "height": scene.source.height,
            "fields": list(scene.source.fields),
        },
        "config": config,
        "status": scene.status,
        "n_points": 0 if scene.cloud is None else len(scene.cloud),
        "table": None if scene.table is None else _plane(scene.table),
        "timings": [{"stage": run.name, "seconds": run.seconds} for run in scene.history],
        "total_seconds": sum(run.seconds for run in scene.history),
        "objects": [_object(obj, _robot(config)) for obj in scene.objects or ()],
    }


def _robot(config: dict[str, Any]) -> np.ndarray | None:
    """The sensor -> robot transform the write stage was given, if any."""
    matrix = config.get("write", {}).get("sensor_to_robot")
    return None if matrix is None else np.array(matrix, dtype=float)


def _plane(plane: Plane) -> dict[str, Any]:
    return {"normal": plane.normal.tolist(), "offset": plane.offset,
            "frame": plane.frame.tolist(), "n_inliers": int(len(plane.inliers))}


def _object(obj: ObjectCluster, robot: np.ndarray | None) -> dict[str, Any]:
    top = None
    if obj.top is not None:
        top = {**_plane(obj.top.plane), "height": obj.top.height,
               "centroid": obj.top.plane.frame[:3, 3].tolist(),
               "outline": None if obj.top.outline is None else _polygon(obj.top.outline)}
    return {"id": obj.id, "n_points": int(len(obj.index)), "status": obj.status,
            "top_surface": top, "grasps": [_grasp(g, robot) for g in obj.grasps]}


def _polygon(poly) -> dict[str, Any]:
    return {"frame": "top_surface", "area": poly.area,
            "exterior": [list(c) for c in poly.exterior.coords],
            "holes": [[list(c) for c in ring.coords] for ring in poly.interiors]}


def _grasp(g: Grasp, robot: np.ndarray | None) -> dict[str, Any]:
    extra = {} if robot is None else {"pose_robot": (robot @ g.pose).tolist()}
    if g.learned is not None:
        extra["learned"] = g.learned
    return {**extra, "method": g.method, "contacts": g.contacts.tolist(),
            "normals": g.normals.tolist(),
            "center": g.center.tolist(), "width": g.width, "approach": g.approach.tolist(),
            "closing": g.closing.tolist(), "pose": g.pose.tolist(), "depth": g.depth,
            "score": g.score,
            "contacts_2d": g.contacts2d.tolist(), "normals_2d": g.normals2d.tolist(),
            "metrics": dict(g.metrics)}


# -- back from the document (for stage files) ----------------------------------------------

def source_from(doc: dict[str, Any]) -> Source:
    i = doc["input"]
    return Source(path=i["path"], sha256=i["sha256"], format=i["format"],
                  n_points=i["n_points"], width=i["width"], height=i["height"],
                  fields=tuple(i["fields"]))


def history_from(doc: dict[str, Any]) -> tuple[StageRun, ...]:
    return tuple(StageRun(t["stage"], t["seconds"]) for t in doc["timings"])


def plane_from(d: dict[str, Any], inliers: np.ndarray) -> Plane:
    return Plane(np.array(d["normal"]), d["offset"], np.array(d["frame"]), inliers)


def polygon_from(d: dict[str, Any]):
    from shapely.geometry import Polygon

    return Polygon(d["exterior"], d["holes"])


def grasp_from(d: dict[str, Any]) -> Grasp:
    a = lambda k: np.array(d[k], dtype=float)  # noqa: E731
    return Grasp(method=d["method"], contacts2d=a("contacts_2d"), normals2d=a("normals_2d"),
                 contacts=a("contacts"), normals=a("normals"), center=a("center"),
                 width=d["width"], approach=a("approach"), closing=a("closing"),
                 pose=a("pose"), depth=d["depth"], score=d["score"], metrics=dict(d["metrics"]),
                 learned=d.get("learned"))
