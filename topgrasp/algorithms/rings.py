"""An outline's rings as flat columns of edges, and its smoothed outward normals.

Normals are the outline's outward normals (out of the material: into a hole on a hole's
ring), smoothed over `smoothing` metres of boundary either side of a contact: the
length-weighted sum of the edge normals over that stretch, which is exactly the normal of the
chord joining the stretch's two ends, so it costs two interpolations along the ring. A jagged
outline (millimetre noise, 2-3 mm between hull vertices, single edges tens of degrees off)
then still gives stable normals; on a circle the smoothed normal stays exactly radial.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

# The default smoothing, metres either side of a contact: half a finger pad (a pad rests on
# the outermost bumps of ~2 cm of boundary, not on one hull edge). On the box tops of real
# Kinect and RealSense scans (outline vertices 0.3-2 mm off their side's line), the smoothed
# normals' median error against the side is 7 deg at 3 mm, 5 deg at 5 mm, 3 deg at 10 mm
# (90th percentile 18, 16, 10 deg); corners and notches narrower than this get rounded.
SMOOTHING = 0.01

# Relative to the outline's size: a pair of contacts this close is no candidate (a line
# grazing a vertex), a chord this short gives no smoothed normal.
TINY = 1e-9


def outline_normals(outline, points, smoothing: float = SMOOTHING) -> np.ndarray:
    """Smoothed outward normals of an outline at points on its boundary.

    outline   : shapely Polygon (holes allowed), either winding
    points    : (Q, 2) points on the boundary (off it, the nearest point of the nearest ring)
    smoothing : metres of boundary either side of each point (0: the raw edge normal)
    Returns (Q, 2) float64 unit normals, pointing out of the material (into a hole on a
    hole's ring), the same that `candidates` (algorithms/candidates.py) gives its contacts.
    Raises ValueError for an outline that is not a non-empty Polygon with area, or points
    that are not (Q, 2).
    """
    if not smoothing >= 0:
        raise ValueError(f"smoothing must be >= 0, got {smoothing!r}")
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must be (Q, 2), got shape {p.shape}")
    table = None
    if isinstance(outline, Polygon) and not outline.is_empty and outline.area > 0:
        table = RingTable.of(outline)
    if table is None:
        raise ValueError("the outline must be a non-empty Polygon with area")
    if len(p) == 0:
        return np.empty((0, 2))
    rings = np.array([outline.exterior, *outline.interiors], dtype=object)
    geoms = shapely.points(p)
    ring = np.argmin(shapely.distance(rings[:, None], geoms[None, :]), axis=0)
    arc = shapely.line_locate_point(rings[ring], geoms)
    edge = table.edge_at(ring, arc)
    into = table.offset_into(edge, arc)
    return np.column_stack(smoothed_normals(table, edge, into, float(smoothing)))


@dataclass(frozen=True, eq=False)
class RingTable:
    """Every edge of every ring (exterior first, then the holes, as shapely lists them), as
    flat columns: numpy's 1-D gathers are several times faster than its row gathers.

    x, y     : (E,) the edge's start vertex, relative to `origin` (for precision); every
               vertex starts one edge, closing duplicates dropped
    dx, dy   : (E,) the edge's vector; nx, ny (E,) its outward unit normal (0 if degenerate)
    end      : (E,) the row of the edge starting where this one ends
    ring     : (E,) ring of the edge; arc0 (E,) arc length along its ring at the edge's
               start; length (E,); global_arc0 (E,) arc0 plus the perimeters of the rings
               before (increasing over all rows)
    ring_edges : (R + 1,) first row of each ring; perimeter (R,); side (R,) +1 when the
               outward normal is on the right of the ring's direction, else -1
    origin   : (2,) the outline's bounds centre; size : its bounds diagonal
    """

    x: np.ndarray
    y: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    end: np.ndarray
    ring: np.ndarray
    arc0: np.ndarray
    length: np.ndarray
    global_arc0: np.ndarray
    ring_edges: np.ndarray
    perimeter: np.ndarray
    side: np.ndarray
    origin: np.ndarray
    size: float

    @classmethod
    def of(cls, outline: Polygon) -> RingTable | None:
        coords = [shapely.get_coordinates(r)[:-1] for r in (outline.exterior, *outline.interiors)]
        if any(len(c) < 3 for c in coords):
            return None
        xmin, ymin, xmax, ymax = outline.bounds
        origin = np.array([0.5 * (xmin + xmax), 0.5 * (ymin + ymax)])
        size = float(np.hypot(xmax - xmin, ymax - ymin))
        counts = np.array([len(c) for c in coords])
        ring_edges = np.concatenate([[0], np.cumsum(counts)])
        vertices = np.concatenate(coords) - origin
        if not np.isfinite(vertices).all():
            return None
        x, y = vertices[:, 0].copy(), vertices[:, 1].copy()
        ring = np.repeat(np.arange(len(coords)), counts)
        end = np.arange(1, len(x) + 1)
        end[ring_edges[1:] - 1] = ring_edges[:-1]  # each ring's last edge closes it
        dx, dy = x[end] - x, y[end] - y
        length = np.hypot(dx, dy)
        perimeter = np.bincount(ring, weights=length, minlength=len(coords))
        if not np.all(perimeter > 0):
            return None
        global_arc0 = np.cumsum(length) - length
        arc0 = global_arc0 - global_arc0[ring_edges[:-1]][ring]
        # Shoelace sign per ring: a counter-clockwise ring has its inside on the left; a
        # hole's material is outside it, so its outward normal is the other way.
        ccw = np.bincount(ring, weights=x * dy - y * dx, minlength=len(coords)) > 0
        side = np.where(ccw, 1.0, -1.0) * np.where(np.arange(len(coords)) > 0, -1.0, 1.0)
        scale = side[ring] / np.where(length > 0, length, np.inf)
        return cls(
            x=x,
            y=y,
            dx=dx,
            dy=dy,
            nx=dy * scale,
            ny=-dx * scale,
            end=end,
            ring=ring,
            arc0=arc0,
            length=length,
            global_arc0=global_arc0,
            ring_edges=ring_edges,
            perimeter=perimeter,
            side=side,
            origin=origin,
            size=size,
        )

    def edge_at(self, ring: np.ndarray, arc: np.ndarray) -> np.ndarray:
        """(Q,) row of the edge holding arc length `arc` (Q,) along ring `ring` (Q,), wrapped."""
        a = np.mod(arc, self.perimeter[ring])
        first = self.ring_edges[ring]
        # "right": an arc at a vertex belongs to the edge starting there, past zero-length
        # edges.
        e = np.searchsorted(self.global_arc0, self.global_arc0[first] + a, side="right") - 1
        return np.clip(e, first, self.ring_edges[ring + 1] - 1)

    def stretch_ends(self, h_ring: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For every edge's start s: the edge holding s + h, and how far into it s + h lies.

        h_ring : (R,) h per ring. Returns edge (E,) and offset (E,) in [0, that edge's length].
        """
        target = self.arc0 + h_ring[self.ring]
        e = self.edge_at(self.ring, target)
        return e, self.offset_into(e, target)

    def offset_into(self, edge: np.ndarray, arc: np.ndarray) -> np.ndarray:
        """(Q,) how far arc length `arc` (Q,), wrapped, lies past the start of `edge` (Q,),
        the edge holding it (as `edge_at` finds it)."""
        perimeter, length = self.perimeter[self.ring[edge]], self.length[edge]
        a = np.mod(arc - self.arc0[edge], perimeter)
        # Rounding may leave an arc a hair outside its edge (an edge's end at arc0 + length
        # = perimeter, an arc a hair before the edge's start that `edge_at` put on it, now
        # wrapped to almost a lap): snap to the nearer end.
        a[a > 0.5 * (length + perimeter)] = 0.0
        return np.minimum(a, length)

    def walk(self, edge: np.ndarray, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The point `offset` (Q,) metres along the ring past the start of `edge` (Q,).

        Returns its edge (Q,) and its offset into that edge (Q,). Binary search over thousands
        of unsorted queries is branch-bound; callers' starting edges are a step or two short,
        so a few vectorised steps, with no wrapping arithmetic, are cheaper.
        """
        e, offset = edge.copy(), offset.copy()
        active = np.arange(len(e))
        for _ in range(len(self.x)):  # a lap at most; usually one or two steps
            length = self.length[e[active]]
            beyond = offset[active] >= length
            if not beyond.any():
                break
            active = active[beyond]
            offset[active] -= length[beyond]
            e[active] = self.end[e[active]]
        return e, offset

    def point_on(self, edge: np.ndarray, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x (Q,), y (Q,) of the point `offset` (Q,) metres into edges `edge` (Q,)."""
        length = self.length[edge]
        t = np.clip(offset / np.where(length > 0, length, np.inf), 0.0, 1.0)
        return self.x[edge] + t * self.dx[edge], self.y[edge] + t * self.dy[edge]


def smoothed_normals(
    table: RingTable, edge: np.ndarray, into: np.ndarray, smoothing: float
) -> tuple[np.ndarray, np.ndarray]:
    """x (Q,), y (Q,) of the outward unit normals at the points `into` (Q,) metres past the
    start of edges `edge` (Q,).

    The length-weighted sum of the edge normals over the ring's stretch [s - h, s + h] is
    the outward perpendicular of the chord between the stretch's ends (the integral of the
    unit tangent is the displacement), so no edge in between is visited. h is capped at a
    quarter of the ring's perimeter, so that a small hole's chord is still long.
    """
    raw_x, raw_y = table.nx[edge], table.ny[edge]
    if smoothing <= 0 or len(edge) == 0:
        return raw_x, raw_y
    ring = table.ring[edge]
    h_ring = np.minimum(smoothing, 0.25 * table.perimeter)
    # Where each edge's start +- h lies; a contact's stretch ends lie as far past those as
    # the contact lies past its edge's start.
    ahead, ahead_offset = table.stretch_ends(h_ring)
    behind, behind_offset = table.stretch_ends(-h_ring)
    q = len(edge)
    ends, offsets = table.walk(
        np.concatenate([ahead[edge], behind[edge]]),
        np.concatenate([ahead_offset[edge], behind_offset[edge]]) + np.concatenate([into, into]),
    )
    px, py = table.point_on(ends, offsets)
    side = table.side[ring]
    nx, ny = side * (py[:q] - py[q:]), side * (px[q:] - px[:q])
    norm = np.sqrt(nx * nx + ny * ny)
    # A stretch that folds back onto itself (a hairline spike) has no chord to speak of.
    flat = norm <= TINY * table.size
    norm[flat] = 1.0
    return np.where(flat, raw_x, nx / norm), np.where(flat, raw_y, ny / norm)
