"""The PNG of one scene: the sensor's view and a top-down view in the table frame (matplotlib).

Left, the scene as the sensor saw it: an organized cloud as its image (its colours, else grey
by distance), an unorganized one splatted into a camera's at the sensor (geometry.sensor_view),
each object's pixels tinted with its colour, the top outlines, contacts, finger
footprints and object ids projected into it. Right, from above in the table frame, zoomed to the
objects: the table grey, objects in their colours, outlines, each grasp's contacts, closing
line, fingers (filled) and hand (dashed), object ids.

Drawn on an Agg canvas of its own (no pyplot, no display, no global state).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from topgrasp.viz.geometry import (
    MISSING_GREY,
    footprint,
    grasp_boxes,
    gripper_of,
    object_colour,
    outline_rings,
    point_colours,
    sensor_image,
    sensor_view,
    thin,
    to_frame,
)
from topgrasp.viz.labels import LabelledCloud

SIZE = (14.0, 6.4)  # inches
DPI = 100
# Points drawn per top-down scatter (table; objects): enough to look solid at this size, few
# enough to draw in about 0.1 s.
MAX_TABLE_POINTS = 30_000
MAX_OBJECT_POINTS = 40_000
# Margin (m) around the objects in the top-down view.
MARGIN = 0.05

CONTACT = {
    "marker": "o",
    "s": 22,
    "c": "red",
    "edgecolors": "white",
    "linewidths": 0.8,
    "zorder": 5,
}
FINGER = {"facecolor": (1.0, 0.85, 0.0, 0.55), "edgecolor": "black", "linewidth": 0.8, "zorder": 4}
HAND = {"facecolor": "none", "edgecolor": "0.25", "linewidth": 0.8, "linestyle": "--", "zorder": 3}


def scene_figure(doc: dict[str, Any], labelled: LabelledCloud):
    """A matplotlib Figure (on an Agg canvas) of the scene: axes[0] the sensor's view (in
    pixels for an organized cloud), axes[1] the top-down view (metres, table frame)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig = Figure(figsize=SIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    sensor, top = fig.subplots(1, 2)
    _sensor_panel(sensor, doc, labelled)
    _top_panel(top, doc, labelled)
    n_grasps = sum(len(o["grasps"]) for o in doc["objects"])
    fig.suptitle(
        f"{Path(doc['input']['path']).name}: {len(doc['objects'])} objects, "
        f"{n_grasps} grasps; status {_short(doc['status'], 90)}"
    )
    fig.legend(
        handles=[
            Line2D([], [], color="black", label="top outline"),
            Line2D([], [], ls="", marker="o", color="red", mec="white", label="contact"),
            Line2D([], [], color="red", label="closing line"),
            Patch(**{k: FINGER[k] for k in ("facecolor", "edgecolor")}, label="finger"),
            Patch(
                **{k: HAND[k] for k in ("facecolor", "edgecolor", "linestyle")},
                label="hand (top-down)",
            ),
            Patch(
                facecolor=(MISSING_GREY,) * 3,
                edgecolor="0.5",
                label="no point, or no depth (sensor view)",
            ),
        ],
        loc="outside lower center",
        ncols=6,
        fontsize=9,
        frameon=False,
    )
    return fig


def _short(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _sensor_panel(ax, doc, labelled: LabelledCloud) -> None:
    cloud = labelled.cloud
    project = sensor_view(cloud)
    ax.imshow(
        sensor_image(cloud, point_colours(cloud, labelled.objects), project),
        interpolation="nearest",
    )
    ax.set_title(
        "as the sensor saw it"
        if cloud.organized
        else "from the sensor (an unorganized cloud: its points projected)",
        fontsize=10,
    )
    ax.set_xticks([])
    ax.set_yticks([])
    ax.autoscale(False)  # overlays reaching past the image must not rescale it
    gripper = gripper_of(doc)
    for obj in doc["objects"]:
        for ring in outline_rings(obj):
            u, v = project(ring).T
            ax.plot(u, v, color="white", linewidth=1.0, zorder=3)
        for grasp in obj["grasps"]:
            for corners in grasp_boxes(grasp, gripper)[:2]:
                _polygon(ax, footprint(project(corners)), FINGER)
            u, v = project(grasp["contacts"]).T
            ax.scatter(u, v, **CONTACT)
    for k, obj in enumerate(doc["objects"]):  # ids just above each object, off its pixels
        uv = project(cloud.points[labelled.objects == k + 1])
        uv = uv[np.isfinite(uv).all(axis=1)]
        if len(uv):
            ax.text(
                np.median(uv[:, 0]),
                uv[:, 1].min(),
                str(obj["id"]),
                fontsize=8,
                ha="center",
                va="bottom",
                zorder=6,
                clip_on=True,
                bbox={
                    "boxstyle": "round,pad=0.15",
                    "facecolor": "white",
                    "alpha": 0.8,
                    "edgecolor": object_colour(k),
                },
            )


def _top_panel(ax, doc, labelled: LabelledCloud) -> None:
    ax.set_title("from above, table frame (m)", fontsize=10)
    if doc["table"] is None:
        ax.text(
            0.5,
            0.5,
            f"no table\n{_short(doc['status'], 60)}",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
        ax.set_axis_off()
        return
    frame = np.asarray(doc["table"]["frame"], dtype=float)
    points = labelled.cloud.points
    table = thin(np.flatnonzero(labelled.table), MAX_TABLE_POINTS)
    mine = thin(np.flatnonzero(labelled.objects), MAX_OBJECT_POINTS)
    flat_table = to_frame(points[table], frame)[:, :2]
    flat_objects = to_frame(points[mine], frame)[:, :2]
    # Zoomed to the objects (the table may reach metres away); the whole table without any.
    shown = flat_objects if len(flat_objects) else flat_table
    if len(shown):
        lo, hi = shown.min(axis=0) - MARGIN, shown.max(axis=0) + MARGIN
        flat_table = flat_table[((flat_table >= lo) & (flat_table <= hi)).all(axis=1)]
    ax.scatter(*flat_table.T, c="0.75", s=1.5, marker=".", linewidths=0, rasterized=True)
    ax.scatter(
        *flat_objects.T,
        c=[object_colour(k - 1) for k in labelled.objects[mine]],
        s=4.0,
        marker=".",
        linewidths=0,
        rasterized=True,
    )
    gripper = gripper_of(doc)
    for k, obj in enumerate(doc["objects"]):
        for ring in outline_rings(obj):
            ax.plot(*to_frame(ring, frame)[:, :2].T, color="black", linewidth=0.9, zorder=3)
        for grasp in obj["grasps"]:
            boxes = grasp_boxes(grasp, gripper)
            for corners, style in zip(boxes, (FINGER, FINGER, HAND)):
                _polygon(ax, footprint(to_frame(corners, frame)[:, :2]), style)
            contacts = to_frame(grasp["contacts"], frame)[:, :2]
            ax.plot(*contacts.T, color="red", linewidth=0.9, zorder=5)
            ax.scatter(*contacts.T, **CONTACT)
        own = flat_objects[labelled.objects[mine] == k + 1]
        if obj["top_surface"] is not None:
            at = to_frame(np.asarray([obj["top_surface"]["centroid"]]), frame)[0, :2]
        elif len(own):
            at = own.mean(axis=0)
        else:
            continue
        label = str(obj["id"])
        if obj["status"] != "ok":
            label += ": " + obj["status"].split(":")[0]
        ax.text(
            *at,
            label,
            fontsize=8,
            ha="center",
            va="center",
            zorder=6,
            bbox={
                "boxstyle": "round,pad=0.15",
                "facecolor": "white",
                "alpha": 0.8,
                "edgecolor": object_colour(k),
            },
        )
    ax.margins(0.02)
    ax.set_aspect("equal", adjustable="datalim")  # fill the panel: widen the limits
    ax.tick_params(labelsize=8)


def _polygon(ax, outline: np.ndarray, style: dict) -> None:
    from matplotlib.patches import Polygon

    if len(outline):
        ax.add_patch(Polygon(outline, closed=True, **style))
