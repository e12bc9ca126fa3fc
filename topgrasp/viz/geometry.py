"""What the pictures draw, in 3-D, and how a 3-D point lands in the sensor's picture.

All input-frame points are metres in the document's frame. The sensor's picture is a pinhole
camera's (`Pinhole`): for an organized cloud it is fitted to the grid, so that 3-D points
(outlines, contacts, fingers) land on the pixels the cloud's own points occupy; for an
unorganized one it is a camera at the input origin (the sensor, as the table stage assumes)
looking at the points' centroid, and the picture is the points splatted into its pixels.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from typing import Any

import numpy as np

from topgrasp.algorithms.collision import gripper_boxes
from topgrasp.gripper import Gripper
from topgrasp.model import Cloud

# Distinct object colours: matplotlib's tab20, its ten strong colours first, then their
# light partners, so that the first ten objects never share a hue.
PALETTE = np.array(
    [
        [int(h[i : i + 2], 16) / 255 for i in (1, 3, 5)]
        for h in (
            "#1f77b4",
            "#ff7f0e",
            "#2ca02c",
            "#d62728",
            "#9467bd",
            "#8c564b",
            "#e377c2",
            "#7f7f7f",
            "#bcbd22",
            "#17becf",
            "#aec7e8",
            "#ffbb78",
            "#98df8a",
            "#ff9896",
            "#c5b0d5",
            "#c49c94",
            "#f7b6d2",
            "#c7c7c7",
            "#dbdb8d",
            "#9edae5",
        )
    ]
)
#: how much of an object pixel's colour is the object's (the rest is the scan's own)
OBJECT_MIX = 0.65
#: grey of a pixel the sensor saw nothing at
MISSING_GREY = 0.12
SPLAT = 2.0  # pixels: how far an unorganized cloud's point spreads into empty pixels


def object_colour(k: int) -> np.ndarray:
    """(3,) RGB in [0, 1] of the document's k-th object."""
    return PALETTE[k % len(PALETTE)]


def point_colours(cloud: Cloud, objects: np.ndarray) -> np.ndarray:
    """(N, 3) RGB in [0, 1]: each point's own colour (grey by distance to the sensor, near
    is light, when the cloud has none), mixed with its object's colour."""
    # one colour for every point (an object sampled from a mesh, all black) says nothing
    if cloud.colors is not None and len(cloud.colors) and np.ptp(cloud.colors, axis=0).any():
        base = cloud.colors / 255.0
    else:
        distance = np.linalg.norm(cloud.points, axis=1)
        finite = np.isfinite(distance)
        grey = np.full(len(distance), MISSING_GREY)
        if finite.any():
            lo, hi = np.percentile(distance[finite], [2, 98])
            grey[finite] = 0.9 - 0.6 * np.clip((distance[finite] - lo) / max(hi - lo, 1e-9), 0, 1)
        base = np.repeat(grey[:, None], 3, axis=1)
    mine = objects > 0
    tint = PALETTE[(objects[mine] - 1) % len(PALETTE)]  # object_colour of each
    base[mine] = (1 - OBJECT_MIX) * base[mine] + OBJECT_MIX * tint
    return base


def thin(rows: np.ndarray, most: int) -> np.ndarray:
    """Every k-th of `rows`, k the smallest step that leaves at most `most` (evenly spread
    over the scan, and the same picture every time)."""
    return rows[:: max(1, -(-len(rows) // most))]


def to_frame(points: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """(N, 3) input-frame points in the local coordinates of a 4x4 frame (local -> input)."""
    frame = np.asarray(frame, dtype=float)
    return (np.asarray(points, dtype=float) - frame[:3, 3]) @ frame[:3, :3]


def from_frame(points: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """(N, 3) local coordinates of a 4x4 frame (local -> input) in the input frame."""
    frame = np.asarray(frame, dtype=float)
    return np.asarray(points, dtype=float) @ frame[:3, :3].T + frame[:3, 3]


def outline_rings(obj: dict[str, Any]) -> list[np.ndarray]:
    """A document object's top outline, exterior then holes, as (K, 3) input-frame rings;
    [] when it has none."""
    top = obj["top_surface"]
    if top is None or top["outline"] is None:
        return []
    rings = [top["outline"]["exterior"], *top["outline"]["holes"]]
    return [
        from_frame(np.c_[np.asarray(r, dtype=float), np.zeros(len(r))], top["frame"]) for r in rings
    ]


def gripper_of(doc: dict[str, Any]) -> Gripper:
    return Gripper(**doc["config"]["gripper"])


# The 8 corners of a box, as (x, y, z) picks of its [min, max] corners.
_CORNERS = np.array(list(product((0, 1), repeat=3)))


def grasp_boxes(grasp: dict[str, Any], gripper: Gripper) -> np.ndarray:
    """(3, 8, 3): the input-frame corners of a document grasp's finger 0, finger 1 and hand
    (collision.gripper_boxes, moved by the grasp's pose). Corner c is (x, y, z) =
    (min or max by the bits of c, 4 2 1)."""
    boxes = gripper_boxes(gripper, grasp["width"], grasp["depth"])
    local = boxes[:, _CORNERS, [0, 1, 2]]  # (3, 8, 3): box b, corner c, axis a
    pose = np.asarray(grasp["pose"], dtype=float)
    return local @ pose[:3, :3].T + pose[:3, 3]


@dataclass(frozen=True, eq=False)
class Pinhole:
    """A camera at the input origin: u = fx * x / z + cx, v = fy * y / z + cy of points in
    its frame (the rows of `rotation` are its axes in the input frame), on an image of
    width x height pixels (pixel (u, v) is column u, row v, centres at whole numbers)."""

    rotation: np.ndarray
    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) (u, v) of (N, 3) input-frame points; NaN for a point at or behind the view."""
        view = np.asarray(points, dtype=float).reshape(-1, 3) @ self.rotation.T
        z = np.where(view[:, 2] > 0, view[:, 2], np.nan)
        return np.c_[self.fx * view[:, 0] / z + self.cx, self.fy * view[:, 1] / z + self.cy]


def sensor_view(cloud: Cloud) -> Pinhole:
    """The camera that saw `cloud`.

    Organized: the camera's pinhole, fitted by least squares to the grid: the column u of each
    finite point in front of the sensor against its x / z, and its row v against y / z (a
    depth camera's cloud, in its optical frame, fits to a fraction of a pixel). Unorganized
    (or an organized cloud with fewer than 2 points in front): a camera looking from the
    origin at the points' centroid, its x axis as near the input's x as can be (for a cloud
    in a camera's frame, nearly that camera), the middle 99 % of the points filling an image
    of about two points per pixel (100 to 960 pixels wide).
    """
    points = cloud.points
    front = np.flatnonzero(np.isfinite(points).all(axis=1) & (points[:, 2] > 0))
    if cloud.organized and len(front) >= 2:
        pixel = cloud.index[front]
        ratio = points[front, :2] / points[front, 2:]
        fit = [
            np.linalg.lstsq(np.c_[ratio[:, i], np.ones(len(front))], grid, rcond=None)[0]
            for i, grid in ((0, pixel % cloud.width), (1, pixel // cloud.width))
        ]
        return Pinhole(
            np.eye(3), fit[0][0], fit[1][0], fit[0][1], fit[1][1], cloud.width, cloud.height
        )
    finite = points[np.isfinite(points).all(axis=1)]
    ahead = finite.mean(axis=0)
    # Points all around the origin have no direction they lie in: look along z.
    z = ahead / np.linalg.norm(ahead) if np.linalg.norm(ahead) > 1e-9 else np.eye(3)[2]
    x = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    unit = Pinhole(np.stack([x, np.cross(z, x), z]), 1.0, 1.0, 0.0, 0.0, 0, 0)
    ratio = unit(finite)
    ratio = ratio[np.isfinite(ratio).all(axis=1)]
    lo, hi = np.percentile(ratio, [0.5, 99.5], axis=0)
    span = np.maximum(hi - lo, 1e-9)
    width = int(np.clip(np.sqrt(len(ratio) / 2 * span[0] / span[1]), 100, 960))
    f = (width - 1) / span[0]
    return Pinhole(
        unit.rotation, f, f, -lo[0] * f, -lo[1] * f, width, int(np.ceil(span[1] * f)) + 1
    )


def sensor_image(cloud: Cloud, colours: np.ndarray, camera: Pinhole) -> np.ndarray:
    """(height, width, 3) the camera's picture of (N, 3) per-point colours: an organized
    cloud's grid as it is; otherwise each point in its pixel, the nearest one where several
    fall in one, and spread over the empty pixels up to SPLAT pixels away (a sparse cloud
    would be a few dots). Pixels without a point, or whose point has no depth (a stereo
    scan's invalid pixels keep a colour), are MISSING_GREY."""
    from scipy import ndimage

    image = np.full((camera.height * camera.width, 3), MISSING_GREY)
    seen = np.isfinite(cloud.points).all(axis=1)
    if cloud.organized and (camera.width, camera.height) == (cloud.width, cloud.height):
        image[cloud.index[seen]] = colours[seen]
        return image.reshape(camera.height, camera.width, 3)
    uv = np.rint(camera(cloud.points))
    inside = np.flatnonzero(
        np.isfinite(uv).all(axis=1)
        & (uv >= 0).all(axis=1)
        & (uv[:, 0] < camera.width)
        & (uv[:, 1] < camera.height)
    )
    pixel = (uv[inside, 1] * camera.width + uv[inside, 0]).astype(np.int64)
    depth = np.linalg.norm(cloud.points[inside], axis=1)
    order = np.lexsort((depth, pixel))  # by pixel, nearest first
    first = order[np.diff(pixel[order], prepend=-1) != 0]
    image[pixel[first]] = colours[inside[first]]
    image = image.reshape(camera.height, camera.width, 3)
    empty = np.ones((camera.height, camera.width), bool)
    empty.flat[pixel[first]] = False
    if empty.all():
        return image
    distance, (i, j) = ndimage.distance_transform_edt(empty, return_indices=True)
    near = empty & (distance <= SPLAT)
    image[near] = image[i[near], j[near]]
    return image


def footprint(corners: np.ndarray) -> np.ndarray:
    """(K, 2) the closed convex outline of (N, 2) points (a box's corners seen from a view),
    NaN points left out; empty when fewer than 3 are left."""
    from shapely.geometry import MultiPoint

    corners = corners[np.isfinite(corners).all(axis=1)]
    hull = MultiPoint(corners).convex_hull if len(corners) >= 3 else None
    if hull is None or hull.geom_type != "Polygon":
        return np.zeros((0, 2))
    return np.asarray(hull.exterior.coords)
