"""The report's grasp points on a top surface's outline, both variants, without its crashes.

Contact 0 is the point of the outline's exterior ring nearest to the grasp centre; contact 1
lies across the centre from it:

- ``"nearest_vertex"`` (the report's PCL variant, a k-d tree over the hull's points): contact
  0 is the exterior vertex nearest to the centre, contact 1 the outline vertex nearest to the
  mirror point 2 * centre - contact 0.
- ``"ray"`` (the report's shapely variant): contact 0 is the nearest point of the exterior
  ring (`nearest_points(com, exterior)` in the report's code, so it may lie mid-edge), contact
  1 the first place where the ray from the centre, away from contact 0, leaves the polygon
  (exterior or hole).

Where the report's code crashed (a MultiPoint or empty intersection, a centroid outside an
L-shaped outline, a contact on the centre) these functions return `Failed` with the reason.
Normals are the outline's outward normals, pointing out of the material (into a hole for a
contact on a hole's ring), whatever the winding of the rings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.ops import polylabel

from topgrasp.model import Failed

CENTER_MODES = ("centroid", "auto")
OPPOSITE_MODES = ("nearest_vertex", "ray")

# Coordinates closer than this (relative to the outline's size) are the same point.
_SAME_POINT = 1e-9


@dataclass(frozen=True, eq=False)
class SeedContacts:
    """Two contacts on an outline.

    contacts : (2, 2) float64, contact 0 then contact 1, in the outline's coordinates
    normals  : (2, 2) float64, unit outward normals of the outline at the contacts
    """

    contacts: np.ndarray
    normals: np.ndarray

    @property
    def width(self) -> float:
        """Distance between the contacts."""
        return float(np.linalg.norm(self.contacts[1] - self.contacts[0]))


def grasp_center(
    outline: Polygon, centroid2d: np.ndarray, mode: str, tolerance: float = 5e-4
) -> np.ndarray | Failed:
    """The point the grasp is built around.

    outline    : shapely Polygon (holes allowed)
    centroid2d : (2,) the report's centre: the mean of the top surface's points (PCL variant)
                 or the polygon's centroid (alphashape variant), whichever the caller chose
    mode       : "centroid": the centroid, Failed when it is not inside the outline (an
                 L-shape, a banana, a ring); "auto": the centroid if inside, else the pole of
                 inaccessibility (`polylabel`, to `tolerance` metres), so that concave shapes
                 still get a centre in their material
    Returns (2,) float64, or Failed. Raises ValueError for an unknown mode.
    """
    if mode not in CENTER_MODES:
        raise ValueError(f"unknown centre mode {mode!r}; valid: {', '.join(CENTER_MODES)}")
    problem = check_outline(outline)
    if problem is not None:
        return problem
    c = _as_point(centroid2d)
    if c is None:
        return Failed("centroid is not a finite 2-D point")
    # Strictly inside: a centroid on the boundary would be its own contact 0.
    if outline.contains(Point(c)):
        return c
    if mode == "centroid":
        return Failed("centroid outside outline")
    pole = np.asarray(polylabel(outline, tolerance=tolerance).coords[0], dtype=np.float64)
    if not outline.contains(Point(pole)):
        return Failed("no interior point found for the centre")
    return pole


def seed_grasp(outline: Polygon, center: np.ndarray, opposite: str) -> SeedContacts | Failed:
    """The report's two contacts around `center`.

    outline  : shapely Polygon (holes allowed); contact 0 is taken on its exterior ring, as
               the report's outlines had no holes
    center   : (2,) a point of the outline (see `grasp_center`)
    opposite : "nearest_vertex" or "ray", see the module docstring
    Returns SeedContacts, or Failed ("centre outside outline", "contact 0 coincides with
    centre", "no opposite contact", ...). Raises ValueError only for an unknown `opposite`.
    """
    if opposite not in OPPOSITE_MODES:
        raise ValueError(f"unknown opposite mode {opposite!r}; valid: {', '.join(OPPOSITE_MODES)}")
    problem = check_outline(outline)
    if problem is not None:
        return problem
    c = _as_point(center)
    if c is None:
        return Failed("centre is not a finite 2-D point")
    if not outline.covers(Point(c)):
        return Failed("centre outside outline")
    xmin, ymin, xmax, ymax = outline.bounds
    size = float(np.hypot(xmax - xmin, ymax - ymin))
    tol = _SAME_POINT * size

    exterior = np.asarray(outline.exterior.coords)[:-1, :2]
    if opposite == "nearest_vertex":
        p0 = exterior[np.argmin(np.linalg.norm(exterior - c, axis=1))]
    else:
        p0 = np.asarray(shapely.shortest_line(outline.exterior, Point(c)).coords[0])[:2]
    away = c - p0
    reach = float(np.linalg.norm(away))
    if reach <= tol:
        return Failed("contact 0 coincides with centre")
    away /= reach

    if opposite == "nearest_vertex":
        # Every ring: PCL's hull cloud, which the report searched, holds holes' points too.
        vertices = np.concatenate([np.asarray(r.coords)[:-1, :2] for r in _rings(outline)])
        p1 = vertices[np.argmin(np.linalg.norm(vertices - (c + reach * away), axis=1))]
    else:
        p1 = _first_exit(outline, c, away, length=reach + 2.0 * size, step=1e-6 * size, tol=tol)
        if p1 is None:
            return Failed("no opposite contact: the reflected ray never leaves the outline")
    if np.linalg.norm(p1 - p0) <= tol:
        return Failed("no opposite contact: it coincides with contact 0")

    n0 = outward_normal(outline.exterior.coords, p0)
    n1 = _polygon_normal(outline, p1)
    return SeedContacts(
        contacts=np.array([p0, p1], dtype=np.float64), normals=np.array([n0, n1], dtype=np.float64)
    )


def outward_normal(ring_coords, point, hole: bool = False) -> np.ndarray:
    """The outward unit normal of a polygon ring at a point on it.

    ring_coords : (M, 2) the ring's vertices, closed or not, either winding
    point       : (2,) a point on the ring (off it, the nearest vertex or edge is used)
    hole        : the ring is a hole: "outward" then points out of the material, into the hole
    At a vertex: the normalised mean of the outward normals of the two edges meeting there;
    on an edge: that edge's outward normal. Returns (2,) float64.
    Raises ValueError for a ring of fewer than three distinct vertices.
    """
    ring = _clean_ring(ring_coords)
    p = np.asarray(point, dtype=np.float64).reshape(-1)[:2]
    start, end = ring, np.roll(ring, -1, axis=0)
    d = end - start
    length = np.linalg.norm(d, axis=1)
    # Shoelace sign: counter-clockwise rings have their outside on the right of each edge.
    signed = 0.5 * np.sum(start[:, 0] * end[:, 1] - end[:, 0] * start[:, 1])
    side = (1.0 if signed > 0 else -1.0) * (-1.0 if hole else 1.0)
    normals = side * np.column_stack([d[:, 1], -d[:, 0]]) / length[:, None]

    extent = float(np.ptp(ring, axis=0).max())
    to_vertex = np.linalg.norm(ring - p, axis=1)
    k = int(np.argmin(to_vertex))
    if to_vertex[k] <= _SAME_POINT * extent:
        n = normals[k - 1] + normals[k]  # edge k-1 ends at vertex k, edge k starts there
        if np.linalg.norm(n) <= 1e-12:  # a spike folding back on itself: out is along it
            n = d[k - 1] / length[k - 1]
    else:
        t = np.clip(np.einsum("ij,ij->i", p - start, d) / length**2, 0.0, 1.0)
        n = normals[int(np.argmin(np.linalg.norm(start + t[:, None] * d - p, axis=1)))]
    return n / np.linalg.norm(n)


def _polygon_normal(outline: Polygon, point: np.ndarray) -> np.ndarray:
    """Outward normal of `outline` at a point on its boundary, on whichever ring holds it."""
    rings = _rings(outline)
    k = int(np.argmin(shapely.distance(rings, Point(point))))
    return outward_normal(rings[k].coords, point, hole=k > 0)


def _first_exit(
    outline: Polygon, c: np.ndarray, u: np.ndarray, length: float, step: float, tol: float
) -> np.ndarray | None:
    """Where the ray c + t u (t > 0) first leaves the polygon, or None.

    The ray may meet the boundary several times (a MultiPoint), run along an edge (a
    LineString) or only graze a vertex; the first point just beyond which the ray is outside
    the polygon is the contact.
    """
    ray = shapely.linestrings([c, c + length * u])
    hits = shapely.get_coordinates(shapely.intersection(outline.boundary, ray))
    if len(hits) == 0:
        return None
    t = (hits - c) @ u
    ahead = t > tol
    hits, t = hits[ahead], t[ahead]
    order = np.argsort(t)
    hits, t = hits[order], t[order]
    beyond = c + (t + step)[:, None] * u
    leaving = ~shapely.contains_xy(outline, beyond[:, 0], beyond[:, 1])
    if not leaving.any():
        return None
    return hits[int(np.argmax(leaving))]


def _rings(outline: Polygon) -> np.ndarray:
    return np.array([outline.exterior, *outline.interiors], dtype=object)


def _clean_ring(ring_coords) -> np.ndarray:
    ring = np.asarray(ring_coords, dtype=np.float64)[:, :2]
    if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    # Repeated vertices make zero-length edges, which have no normal.
    ring = ring[np.any(ring != np.roll(ring, 1, axis=0), axis=1)] if len(ring) > 1 else ring
    if len(ring) < 3:
        raise ValueError(f"a ring needs 3 distinct vertices, got {len(ring)}")
    return ring


def check_outline(outline) -> Failed | None:
    """None for an outline grasps can be found on (a non-empty valid Polygon with area),
    else a Failed saying what it lacks: the seed method's and the candidates' one test."""
    if not isinstance(outline, Polygon) or outline.is_empty:
        return Failed("the outline is not a non-empty Polygon")
    if not outline.area > 0:
        return Failed("the outline has no area")
    if not outline.is_valid:
        return Failed("the outline is not a valid polygon")
    return None


def _as_point(value) -> np.ndarray | None:
    try:
        p = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):  # e.g. a Failed passed on unchecked
        return None
    if p.shape != (2,) or not np.isfinite(p).all():
        return None
    return p.copy()
