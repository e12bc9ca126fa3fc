"""The grasps document: a Scene as JSON (schema `topgrasp.grasps`), and back.

The same document is what `topgrasp detect` writes and what a stage file carries in its
header, so a scene run stage by stage ends in exactly the document `detect` writes.

Each object's `rows` are the rows of the input file its kept points came from, as
run-length counts over the file's row indices (0, 1, 2, ... in file order, one dimension):
counts that alternate between rows outside and rows inside the object, starting outside at
row 0 ([2, 3, 1, 1] = rows 2, 3, 4 and 6; the last count ends the last run inside, nothing
follows it). Not COCO's RLE, which pycocotools cannot read from this: COCO's counts run over
a 2-D mask in column-major order and come with its size. The voxel grid
keeps a scattered half of an object's points, so runs are short; pairs of [start, stop]
made the clutter sample's document 3.5 times as large, these counts 2 times.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from topgrasp import __version__
from topgrasp.errors import InputError
from topgrasp.io.jsonfile import read_json
from topgrasp.io.limits import MAX_COORDINATE, quote
from topgrasp.model import Grasp, ObjectCluster, Plane, Scene, Source, StageRun

SCHEMA = "topgrasp.grasps"
VERSION = 1


def schema(name: str = "grasps") -> dict[str, Any]:
    """A JSON Schema shipped in the package: "grasps" (this document) or "ground_truth"."""
    path = resources.files("topgrasp.schemas").joinpath(f"{name}.schema.json")
    return json.loads(path.read_text())


def scene_document(scene: Scene, config: dict[str, Any]) -> dict[str, Any]:
    """The grasps document of a scene; `config` is the resolved pipeline config."""
    # a scene without a cloud (its load failed) has no objects either
    file_rows = np.zeros(0, np.int64) if scene.cloud is None else scene.cloud.index
    return {
        "schema": SCHEMA,
        "version": VERSION,
        "generator": f"topgrasp {__version__}",
        "frame": "input",
        "units": "metres",
        "input": {
            "path": scene.source.path,
            "sha256": scene.source.sha256,
            "format": scene.source.format,
            "n_points": scene.source.n_points,
            "width": scene.source.width,
            "height": scene.source.height,
            "fields": list(scene.source.fields),
        },
        "config": config,
        "status": scene.status,
        "warnings": list(scene.warnings),
        "n_points": 0 if scene.cloud is None else len(scene.cloud),
        "table": None if scene.table is None else _plane(scene.table),
        "timings": [{"stage": run.name, "seconds": run.seconds} for run in scene.history],
        "total_seconds": sum(run.seconds for run in scene.history),
        "objects": [_object(obj, file_rows, _robot(config)) for obj in scene.objects or ()],
        "excluded": [
            {
                "n_points": int(len(e.index)),
                "reason": e.reason,
                "rows": encode_rows(file_rows[e.index]),
            }
            for e in scene.excluded
        ],
    }


def _robot(config: dict[str, Any]) -> np.ndarray | None:
    """The sensor -> robot transform of the config's robot section, if any."""
    matrix = config.get("robot", {}).get("sensor_to_robot")
    return None if matrix is None else np.array(matrix, dtype=float)


def _plane(plane: Plane) -> dict[str, Any]:
    return {
        "normal": plane.normal.tolist(),
        "offset": plane.offset,
        "frame": plane.frame.tolist(),
        "n_inliers": int(len(plane.inliers)),
    }


def _object(obj: ObjectCluster, file_rows: np.ndarray, robot: np.ndarray | None) -> dict[str, Any]:
    """The object's entry; `file_rows` is Scene.cloud.index, the file row of each cloud row."""
    top = None
    if obj.top is not None:
        top = {
            **_plane(obj.top.plane),
            "height": obj.top.height,
            "centroid": obj.top.plane.frame[:3, 3].tolist(),
            "outline": None if obj.top.outline is None else _polygon(obj.top.outline),
        }
    return {
        "id": obj.id,
        "n_points": int(len(obj.index)),
        "status": obj.status,
        "top_surface": top,
        "grasps": [_grasp(g, robot) for g in obj.grasps],
        "rows": encode_rows(file_rows[obj.index]),
    }


def encode_rows(rows: np.ndarray) -> list[int]:
    """Distinct rows (any order) as the alternating outside / inside counts of `rows`."""
    rows = np.sort(np.asarray(rows, dtype=np.int64))
    if len(rows) == 0:
        return []
    breaks = np.flatnonzero(np.diff(rows) != 1) + 1
    bounds = np.c_[rows[np.r_[0, breaks]], rows[np.r_[breaks - 1, len(rows) - 1]] + 1]
    return np.diff(bounds.ravel(), prepend=0).tolist()


def rows_count(counts: list[int], n_rows: int) -> int:
    """How many rows `counts` (as `encode_rows` makes them) encode, checked without decoding
    them: an even number of non-negative whole counts whose runs end within `n_rows` (the
    rows of the file they index). ValueError saying what is wrong otherwise; a document's
    reader turns it into an InputError naming the file."""
    if not isinstance(counts, list) or len(counts) % 2:
        raise ValueError(f"rows must be an even number of counts, got {quote(counts)}")
    if not all(type(c) is int and c >= 0 for c in counts):
        raise ValueError(f"rows must be counts >= 0, got {quote(counts)}")
    end = sum(counts)  # Python integers: no overflow, however large a count is
    if end > n_rows:
        raise ValueError(f"rows run to row {end - 1}, past the {n_rows} rows of the file")
    return sum(counts[1::2])


def decode_rows(counts: list[int], n_rows: int) -> np.ndarray:
    """The sorted (M,) int64 rows that `encode_rows` encoded as `counts`, rows of a file of
    `n_rows` rows; ValueError (see `rows_count`) for counts that are no such rows, so that
    what is allocated never exceeds the file's rows."""
    rows_count(counts, n_rows)
    if not counts:
        return np.zeros(0, np.int64)
    bounds = np.cumsum(np.asarray(counts, dtype=np.int64)).reshape(-1, 2)
    lengths = bounds[:, 1] - bounds[:, 0]
    # Each run's rows are its start plus 0, 1, ...: one arange over all runs, shifted per run.
    first = np.cumsum(lengths) - lengths
    return np.repeat(bounds[:, 0] - first, lengths) + np.arange(lengths.sum())


def _polygon(poly) -> dict[str, Any]:
    return {
        "frame": "top_surface",
        "area": poly.area,
        "exterior": [list(c) for c in poly.exterior.coords],
        "holes": [[list(c) for c in ring.coords] for ring in poly.interiors],
    }


def _grasp(g: Grasp, robot: np.ndarray | None) -> dict[str, Any]:
    extra = {} if robot is None else {"pose_robot": (robot @ g.pose).tolist()}
    if g.learned is not None:
        extra["learned"] = g.learned
    return {
        **extra,
        "method": g.method,
        "contacts": g.contacts.tolist(),
        "normals": g.normals.tolist(),
        "center": g.center.tolist(),
        "width": g.width,
        "opening": max(g.opening, g.width),
        "approach": g.approach.tolist(),
        "closing": g.closing.tolist(),
        "pose": g.pose.tolist(),
        "depth": g.depth,
        "score": g.score,
        "contacts_2d": g.contacts2d.tolist(),
        "normals_2d": g.normals2d.tolist(),
        "metrics": dict(g.metrics),
    }


def sidecar_of(scan: str | Path) -> Path:
    """Where a scan's ground-truth sidecar is: `<stem>.gt.json` beside it (topgrasp synth
    writes one for every scene)."""
    scan = Path(scan)
    return scan.with_name(scan.stem + ".gt.json")


def input_path(doc: dict[str, Any], doc_path: str | Path, given: str | Path | None = None) -> Path:
    """Where the cloud a grasps document was made from is: `given`, or the document's
    input.path as written, or, when that is a relative path where no file is, relative to
    the document's folder (a result moved together with its scan).

    Raises InputError when neither is there, naming the flag of `cloud_path`.
    """
    if given is not None:
        return Path(given)
    path = Path(doc["input"]["path"])
    if path.is_absolute() or path.exists():
        return path
    beside = Path(doc_path).parent / path
    if not beside.exists():
        raise InputError(
            naming=lambda n: (
                f"{doc_path}: its cloud {path} is neither there nor in "
                f"{Path(doc_path).parent}; give it with {n('cloud_path')}"
            )
        )
    return beside


def read_document(path: str | Path, name: str = "grasps") -> dict[str, Any]:
    """The document in a file, checked against the shipped schema `name` ("grasps", or
    "eval_report" for `topgrasp eval`'s report.json).

    Raises InputError (one line, starting with the path) when the file is missing, is not
    JSON (or too large or deep to read, see io/jsonfile.py), is another kind of document or
    version, or does not follow the schema.
    """
    # eval writes NaN where a score has no value; a grasps document never holds one
    doc = read_json(path, allow_nan=name == "eval_report")
    check_document(doc, str(path), name)
    return doc


def check_document(doc: Any, where: str, name: str = "grasps") -> None:
    """InputError starting with `where` unless `doc` is a document of the shipped schema
    `name`, of the version this topgrasp reads."""
    import jsonschema

    rules = schema(name)
    kind = rules["properties"]["schema"]["const"]
    version = rules["properties"]["version"]["const"]
    if not isinstance(doc, dict) or doc.get("schema") != kind:
        found = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise InputError(f"{where}: not a {kind} document (schema: {quote(found)})")
    if doc.get("version") != version:
        raise InputError(
            f"{where}: {kind} version {quote(doc.get('version'))}; this topgrasp "
            f"reads version {version}"
        )
    error = jsonschema.exceptions.best_match(
        jsonschema.Draft202012Validator(rules).iter_errors(doc)
    )
    if error is not None:
        where_in = "/".join(str(p)[:40] for p in error.absolute_path) or "the document"
        # A message may quote a whole value (a rows array, a scan's row): the start says
        # what is wrong; a oneOf's says nothing more than that.
        message = (
            "matches none of the shapes allowed there"
            if error.validator == "oneOf"
            else error.message
            if len(error.message) <= 120
            else error.message[:117] + "..."
        )
        raise InputError(f"{where}: not a valid {kind} document: {where_in}: {message}")


# -- back from the document (for stage files) ----------------------------------------------


def source_from(doc: dict[str, Any]) -> Source:
    i = doc["input"]
    return Source(
        path=i["path"],
        sha256=i["sha256"],
        format=i["format"],
        n_points=i["n_points"],
        width=i["width"],
        height=i["height"],
        fields=tuple(i["fields"]),
    )


def history_from(doc: dict[str, Any]) -> tuple[StageRun, ...]:
    return tuple(StageRun(t["stage"], t["seconds"]) for t in doc["timings"])


def plane_from(d: dict[str, Any], inliers: np.ndarray, what: str = "the table") -> Plane:
    """The plane of a document's `d`; ValueError naming it (`what`) unless it is one that
    topgrasp could have written: a unit normal, an offset and frame within the clouds'
    coordinates, so that what is computed from it (heights, rebuilt surfaces) stays finite."""
    normal, frame = np.array(d["normal"], dtype=float), np.array(d["frame"], dtype=float)
    # small components first: the norm of [1e308, 1e308, 0] overflows (a RuntimeWarning)
    if not (np.all(np.abs(normal) <= 1.5) and abs(float(np.linalg.norm(normal)) - 1) < 1e-6):
        raise ValueError(f"{what}'s normal {quote(d['normal'])} is not a unit vector")
    if not (abs(d["offset"]) <= MAX_COORDINATE and np.all(np.abs(frame) <= MAX_COORDINATE)):
        raise ValueError(f"{what}'s offset or frame is beyond +-{MAX_COORDINATE:.0e}")
    return Plane(normal, d["offset"], frame, inliers)


def polygon_from(d: dict[str, Any]):
    from shapely.geometry import Polygon

    return Polygon(d["exterior"], d["holes"])


def grasp_from(d: dict[str, Any]) -> Grasp:
    a = lambda k: np.array(d[k], dtype=float)  # noqa: E731
    return Grasp(
        method=d["method"],
        contacts2d=a("contacts_2d"),
        normals2d=a("normals_2d"),
        contacts=a("contacts"),
        normals=a("normals"),
        center=a("center"),
        width=d["width"],
        opening=d.get("opening", d["width"]),
        approach=a("approach"),
        closing=a("closing"),
        pose=a("pose"),
        depth=d["depth"],
        score=d["score"],
        metrics=dict(d["metrics"]),
        learned=d.get("learned"),
    )
