"""The interactive 3-D view of one scene: a self-contained HTML page (plotly).

In the table frame (z up) when there is a table, else the input frame: the table's points
grey, each object's in its colour (both thinned to a few tens of thousands), the top
outlines, the contacts (hover: object, grasp, width, score) and the gripper of every grasp,
fingers solid and hand translucent. plotly.js is embedded, so the page works offline
(about 5 MB, most of it plotly.js).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from topgrasp.viz.geometry import (
    grasp_boxes,
    gripper_of,
    object_colour,
    outline_rings,
    thin,
    to_frame,
)
from topgrasp.viz.labels import LabelledCloud

MAX_TABLE_POINTS = 20_000
MAX_OBJECT_POINTS = 40_000

# The 12 triangles of a box over its corners as geometry.grasp_boxes orders them (corner
# c = 4 x + 2 y + z, each bit a min or max): two per face.
_TRIANGLES = np.array(
    [
        [0, 1, 3],
        [0, 3, 2],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 3, 7],
        [2, 7, 6],
        [0, 2, 6],
        [0, 6, 4],
        [1, 3, 7],
        [1, 7, 5],
    ]
)


def _rgb(colour) -> str:
    r, g, b = (round(255 * c) for c in colour)
    return f"rgb({r},{g},{b})"


def scene_figure_3d(doc: dict[str, Any], labelled: LabelledCloud):
    """A plotly Figure: traces "table", "object <id>" (one per object), "outline <id>",
    "contacts", "fingers", "hands"."""
    import plotly.graph_objects as go

    frame = np.eye(4) if doc["table"] is None else np.asarray(doc["table"]["frame"], float)
    points = labelled.cloud.points

    def local(p):
        return to_frame(p, frame)

    traces = []
    table = local(points[thin(np.flatnonzero(labelled.table), MAX_TABLE_POINTS)])
    traces.append(
        go.Scatter3d(
            x=table[:, 0],
            y=table[:, 1],
            z=table[:, 2],
            mode="markers",
            name="table",
            marker={"size": 1, "color": "rgb(170,170,170)"},
            hoverinfo="skip",
        )
    )
    # One step for all objects, so that each keeps its share of the points.
    step = max(1, -(-np.count_nonzero(labelled.objects) // MAX_OBJECT_POINTS))
    gripper = gripper_of(doc)
    contacts, hover, boxes = [], [], []
    for k, obj in enumerate(doc["objects"]):
        mine = local(points[np.flatnonzero(labelled.objects == k + 1)[::step]])
        traces.append(
            go.Scatter3d(
                x=mine[:, 0],
                y=mine[:, 1],
                z=mine[:, 2],
                mode="markers",
                name=f"object {obj['id']}",
                marker={"size": 1.5, "color": _rgb(object_colour(k))},
                hovertext=f"object {obj['id']}: {obj['status']}",
                hoverinfo="text",
            )
        )
        rings = [np.vstack([local(r), np.full((1, 3), np.nan)]) for r in outline_rings(obj)]
        if rings:
            line = np.vstack(rings)  # NaN rows break the line between rings
            traces.append(
                go.Scatter3d(
                    x=line[:, 0],
                    y=line[:, 1],
                    z=line[:, 2],
                    mode="lines",
                    name=f"outline {obj['id']}",
                    line={"color": "black", "width": 3},
                    hoverinfo="skip",
                )
            )
        for j, grasp in enumerate(obj["grasps"]):
            contacts.append(local(grasp["contacts"]))
            hover += [
                (
                    f"object {obj['id']} grasp {j}: width {grasp['width'] * 1000:.1f} mm, "
                    f"score {grasp['score']:.2f}"
                )
            ] * 2
            boxes.append(local(grasp_boxes(grasp, gripper).reshape(-1, 3)).reshape(3, 8, 3))
    if contacts:
        c = np.vstack(contacts)
        traces.append(
            go.Scatter3d(
                x=c[:, 0],
                y=c[:, 1],
                z=c[:, 2],
                mode="markers",
                name="contacts",
                marker={"size": 4, "color": "red"},
                hovertext=hover,
                hoverinfo="text",
            )
        )
        boxes = np.array(boxes)  # (grasps, 3 boxes, 8 corners, 3)
        traces.append(_boxes(go, boxes[:, :2], "fingers", "rgb(255,216,0)", 1.0))
        traces.append(_boxes(go, boxes[:, 2:], "hands", "rgb(90,90,90)", 0.2))
    n_grasps = sum(len(o["grasps"]) for o in doc["objects"])
    title = (
        f"{Path(doc['input']['path']).name}: {len(doc['objects'])} objects, {n_grasps} "
        f"grasps; status {doc['status']} ({'table' if doc['table'] else 'input'} frame, m)"
    )
    return go.Figure(
        traces,
        layout={
            "title": title,
            "scene": {"aspectmode": "data"},
            "legend": {"itemsizing": "constant"},
        },
    )


def _boxes(go, corners: np.ndarray, name: str, colour: str, opacity: float):
    """One Mesh3d of many boxes: corners (..., 8, 3)."""
    corners = corners.reshape(-1, 8, 3)
    faces = (_TRIANGLES[None] + 8 * np.arange(len(corners))[:, None, None]).reshape(-1, 3)
    v = corners.reshape(-1, 3)
    return go.Mesh3d(
        x=v[:, 0],
        y=v[:, 1],
        z=v[:, 2],
        i=faces[:, 0],
        j=faces[:, 1],
        k=faces[:, 2],
        name=name,
        color=colour,
        opacity=opacity,
        flatshading=True,
        showlegend=True,
        hoverinfo="skip",
    )


def write_html(fig, path: str | Path) -> None:
    """The figure as one self-contained HTML file (plotly.js embedded: works offline)."""
    import plotly.io as pio

    pio.write_html(fig, file=str(path), include_plotlyjs=True, full_html=True, auto_open=False)
