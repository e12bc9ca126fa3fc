"""Two-finger grasp candidates on a top surface's outline, from many closing directions.

Three kinds (`CANDIDATE_KINDS`), all pairs of points on the outline's boundary:

- ``"antipodal"``: the outline is cut by parallel lines, `spacing` apart, for `directions`
  closing directions evenly spread over [0, pi). On each line the outermost pair, where the
  line first enters and finally leaves the outline, is what fingers closing from outside the
  whole top touch. A line through a concave outline (a banana across both arms, an L) also
  crosses several pieces of material; a finger reaches a boundary point only from outside
  the material, and the gap beyond each end of such a piece is outside, so each piece's two
  ends are a candidate too (whether a finger fits into the gap is for later stages to judge).
- ``"rim"``: such a piece with an end on a hole's ring: a pinch across a bowl's or mug's
  wall, one finger inside the hole.
- ``"principal_axis"``: the report's unbuilt principal axis method (its section V.B): lines
  through the surface's centroid along its minor and major axes (from the covariance of the
  surface's points when given, else the outline's area moments), their outermost pair and
  each piece of material they cross.

The crossings are computed in numpy, not by shapely's overlay (a few hundred lines times a
polygon would cost tens of milliseconds): each edge crosses the lines whose offset lies in
its half-open span of offsets, a rule that counts a line through a vertex once and a line
along an edge never, so every line has an even number of crossings and, sorted along the
line, pairs (0, 1), (2, 3), ... are the pieces of material. Contacts lie on their edges to
rounding. Their normals are the outline's outward normals, smoothed along it
(algorithms/rings.py).

Contacts of a candidate are ordered along its closing direction: contact 0 is where the
finger moving along the line meets the boundary first. Candidates whose normals are more than
`max_angle_deg` off the closing line are dropped: near-tangent chords (the short cuts across a
disk's or a box's edge) hold under no friction and would otherwise outnumber the useful ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topgrasp.algorithms.columns import finite_rows
from topgrasp.algorithms.rings import SMOOTHING, TINY, RingTable, smoothed_normals
from topgrasp.algorithms.seed_grasp import check_outline

CANDIDATE_KINDS = ("antipodal", "principal_axis", "rim")
ANTIPODAL, PRINCIPAL_AXIS, RIM = range(len(CANDIDATE_KINDS))

# Candidates whose contacts (midpoint and span, see `_first_of_duplicates`) fall in the same
# cell of this size (metres) are the same candidate.
DUPLICATE = 1e-3


@dataclass(frozen=True, eq=False)
class Candidates:
    """Grasp candidates on one outline.

    contacts : (K, 2, 2) float64, contact 0 and contact 1 of each candidate, in the outline's
               plane; contact 1 - contact 0 is the closing direction
    normals  : (K, 2, 2) float64, unit outward normals of the outline at the contacts, smoothed
    kind     : (K,) int64, index into CANDIDATE_KINDS
    """

    contacts: np.ndarray
    normals: np.ndarray
    kind: np.ndarray

    @property
    def widths(self) -> np.ndarray:
        """(K,) distance between the contacts."""
        return np.linalg.norm(self.contacts[:, 1] - self.contacts[:, 0], axis=1)

    def __len__(self) -> int:
        return len(self.kind)


def empty_candidates() -> Candidates:
    """Candidates with K = 0."""
    return Candidates(
        contacts=np.empty((0, 2, 2)), normals=np.empty((0, 2, 2)), kind=np.empty(0, dtype=np.int64)
    )


def candidates(
    outline,
    *,
    directions: int = 36,
    spacing: float = 0.004,
    smoothing: float = SMOOTHING,
    min_width: float = 0.0,
    max_width: float = 0.085,
    max_angle_deg: float = 75.0,
    points2d: np.ndarray | None = None,
    through: np.ndarray | None = None,
) -> Candidates:
    """All candidates of every kind on an outline, deduplicated.

    outline       : shapely Polygon (holes allowed), metres; anything else (empty, invalid,
                    no area, not a Polygon, a Failed) gives empty Candidates
    directions    : number of closing directions, evenly spread over [0, pi)
    spacing       : metres between parallel lines; for every direction one line passes
                    through the centre (the points' mean when given, else the outline's
                    area centroid)
    smoothing     : metres of boundary either side of a contact its normal is averaged over
                    (0: the raw normal of the contact's edge); see SMOOTHING for the default
    min_width, max_width : kept widths, metres (inclusive)
    max_angle_deg : kept when both contact normals lie within this angle of the closing line
                    (contact 0's against it, contact 1's along it)
    points2d      : (N, 2) the top surface's points; their mean and covariance give the
                    principal axes (else the outline's area centroid and moments)
    through       : (M, 2) closing directions (any length) of one more line each through
                    the centre, besides the sweep's (which need not contain them), e.g. a
                    preferred direction; their pairs are of kind antipodal (rim where a
                    piece touches a hole), as the sweep's
    Returns Candidates ordered principal_axis first, then the `through` lines, then per
    direction and line; of near duplicates (contacts within ~DUPLICATE, either order) the
    first is kept.
    Raises ValueError for parameters out of range (configuration mistakes), never for the
    outline.
    """
    if int(directions) != directions or directions < 1:
        raise ValueError(f"directions must be a positive integer, got {directions!r}")
    if not spacing > 0:
        raise ValueError(f"spacing must be > 0, got {spacing!r}")
    if not smoothing >= 0:
        raise ValueError(f"smoothing must be >= 0, got {smoothing!r}")
    if not 0 < max_angle_deg <= 90:
        raise ValueError(f"max_angle_deg must be in (0, 90], got {max_angle_deg!r}")
    pts = None
    if points2d is not None:
        pts = np.asarray(points2d, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"points2d must be (N, 2), got shape {pts.shape}")
        # no copy when all are finite: it cost more than the rest of the principal axes
        finite = finite_rows(pts)
        if not finite.all():
            pts = pts[finite]

    if check_outline(outline) is not None:
        return empty_candidates()
    table = RingTable.of(outline)
    if table is None:
        return empty_candidates()

    centre, axes = _principal_axes(table, pts)
    # The principal lines: one per axis through the centre (a spacing far beyond the
    # outline leaves only line 0); the axis is the closing direction, as in the report.
    axis_angles = np.arctan2(axes[:, 1], axes[:, 0]) % np.pi
    far = 100.0 * (table.size + float(np.hypot(*(centre - table.origin))))
    sweep = np.pi * np.arange(int(directions)) / int(directions)
    angles, spacings, kinds = [axis_angles], [np.full(len(axis_angles), far)], [PRINCIPAL_AXIS]
    if through is not None and len(through):
        extra = np.asarray(through, dtype=np.float64).reshape(-1, 2)
        extra = extra[np.isfinite(extra).all(axis=1) & (np.hypot(*extra.T) > 0)]
        angles.append(np.arctan2(extra[:, 1], extra[:, 0]) % np.pi)
        spacings.append(np.full(len(extra), far))
        kinds.append(ANTIPODAL)
    angles.append(sweep)
    spacings.append(np.full(len(sweep), float(spacing)))
    kinds.append(ANTIPODAL)
    # All families in one call: per call, its fixed cost (some 40 numpy calls) is about as
    # much as the sweep's arithmetic.
    pairs = _line_pairs(
        table,
        np.concatenate(angles),
        centre,
        np.concatenate(spacings),
        np.repeat(kinds, [len(a) for a in angles]),
    )
    first, second, kind = pairs.first, pairs.second, pairs.kind
    edge, into, x, y = pairs.edge, pairs.into, pairs.x, pairs.y

    dx, dy = x[second] - x[first], y[second] - y[first]
    width = np.hypot(dx, dy)
    keep = (width > TINY * table.size) & (width >= min_width) & (width <= max_width)
    first, second, kind = first[keep], second[keep], kind[keep]
    dx, dy, width = dx[keep], dy[keep], width[keep]
    if len(kind) == 0:
        return empty_candidates()

    # Normals only for the crossings still in use: the width limits drop most of them.
    used = np.zeros(len(edge), dtype=bool)
    used[first] = used[second] = True
    rows = np.flatnonzero(used)
    row_of = np.cumsum(used) - 1
    nx, ny = smoothed_normals(table, edge[rows], into[rows], float(smoothing))
    i0, i1 = row_of[first], row_of[second]
    n0x, n0y, n1x, n1y = nx[i0], ny[i0], nx[i1], ny[i1]

    # Contact 0's normal must face the finger coming along +u, contact 1's the one coming
    # back: both within max_angle_deg of the closing line.
    facing = np.minimum(-(n0x * dx + n0y * dy), n1x * dx + n1y * dy) / width
    keep = facing >= np.cos(np.radians(max_angle_deg)) - 1e-12
    if not keep.any():
        return empty_candidates()
    f, s_ = first[keep], second[keep]
    contacts = (
        np.stack([np.column_stack([x[f], y[f]]), np.column_stack([x[s_], y[s_]])], axis=1)
        + table.origin
    )
    normals = np.stack(
        [np.column_stack([n0x[keep], n0y[keep]]), np.column_stack([n1x[keep], n1y[keep]])], axis=1
    )
    kind = kind[keep]

    keep = _first_of_duplicates(contacts, DUPLICATE)
    return Candidates(contacts=contacts[keep], normals=normals[keep], kind=kind[keep])


@dataclass(frozen=True, eq=False)
class _Pairs:
    """Pairs of crossings on families of lines.

    first, second : (P,) rows of the pairs' crossings, ordered along the line; kind (P,)
    edge, into, x, y : (C,) per crossing: its edge row, how far it lies past the edge's
                  start (metres), its point relative to the table's origin
    """

    first: np.ndarray
    second: np.ndarray
    kind: np.ndarray
    edge: np.ndarray
    into: np.ndarray
    x: np.ndarray
    y: np.ndarray


def _line_pairs(
    table: RingTable,
    angles: np.ndarray,
    through: np.ndarray,
    spacings: np.ndarray,
    kinds: np.ndarray,
) -> _Pairs:
    """Candidate pairs on families of parallel lines.

    angles   : (D,) closing directions, radians; family d holds the lines along
               u = (cos, sin) at offsets through . v + k spacings[d] (v = u turned +90 deg),
               k any integer, wherever they cross the outline
    through  : (2,) a point every family has a line through (input coordinates)
    kinds    : (D,) per family, the kind of its outermost pairs, and of its pieces unless
               they touch a hole (ANTIPODAL becomes RIM there; PRINCIPAL_AXIS stays)
    Pairs are listed family by family, line by line, each line's outermost pair before its
    pieces.
    """
    cos, sin = np.cos(angles), np.sin(angles)
    n_dir = len(angles)
    rel = np.asarray(through, dtype=np.float64) - table.origin
    # Line index as a continuous coordinate per vertex, computed once per vertex so that the
    # two edges meeting at it classify it identically (the parity argument needs that).
    f = (
        np.multiply.outer(table.y, cos)
        - np.multiply.outer(table.x, sin)
        - (rel[1] * cos - rel[0] * sin)
    ) / spacings  # (E, D)
    fb = np.take(f, table.end, axis=0)
    # Edge e crosses line k iff min(fa, fb) <= k < max(fa, fb): lines ceil(lo) .. ceil(hi)-1.
    k_lo = np.ceil(np.minimum(f, fb))
    count = np.ceil(np.maximum(f, fb))
    count -= k_lo
    flat = np.flatnonzero(count)
    c = np.take(count, flat).astype(np.int64)
    total = int(c.sum())
    if total == 0:
        no = np.empty(0, dtype=np.int64)
        return _Pairs(no, no, no, no, np.empty(0), np.empty(0), np.empty(0))
    # One row per crossing; k runs k_lo, k_lo + 1, ... within each (edge, family).
    cell = np.repeat(flat, c)
    k = np.take(k_lo, cell) + (np.arange(total) - np.repeat(np.cumsum(c) - c, c))
    e, d = cell // n_dir, cell % n_dir
    fa_, fb_ = np.take(f, cell), np.take(fb, cell)
    t = np.clip((k - fa_) / (fb_ - fa_), 0.0, 1.0)
    x = table.x[e] + t * table.dx[e]
    y = table.y[e] + t * table.dy[e]
    s = x * cos[d] + y * sin[d]

    # Sort by line, then along it, as one float key (lines numbered from 0, s spanning less
    # than `span`). lexsort is several times slower; so is sorting the key directly: first
    # by line alone (a radix sort for 16-bit ids), which leaves the key in short unsorted
    # runs that the stable sort (timsort) then merges in about linear time.
    k_int = k.astype(np.int64)
    line = d * (int(k_int.max() - k_int.min()) + 1) + (k_int - k_int.min())
    span = 2.0 * (table.size + float(np.hypot(*rel))) + 1e-12
    key = line * span + (s - s.min())
    narrow = np.int16 if line.max() < 2**15 else np.int64
    order = np.argsort(line.astype(narrow), kind="stable")
    order = order[np.argsort(key[order], kind="stable")]
    line, e, x, y, t = line[order], e[order], x[order], y[order], t[order]
    # np.concatenate, not np.r_: the same arrays without its index-trick overhead
    new_line = np.concatenate([[True], line[1:] != line[:-1]])
    starts = np.flatnonzero(new_line)
    sizes = np.diff(np.append(starts, total))
    # Every line crosses each ring an even number of times; an odd count could only come
    # from an invalid ring, and its pairing would then be meaningless.
    good = sizes % 2 == 0
    outer_first, outer_second = starts[good], starts[good] + sizes[good] - 1
    many = np.repeat(good & (sizes > 2), sizes)
    even = (np.arange(total) - np.repeat(starts, sizes)) % 2 == 0
    piece_first = np.flatnonzero(many & even)
    piece_second = piece_first + 1
    ring = table.ring[e]
    on_hole = (ring[piece_first] > 0) | (ring[piece_second] > 0)
    family = np.take(kinds, d[order])  # per crossing, its family's kind
    piece_kind = np.take(family, piece_first)
    piece_kind = np.where(on_hole & (piece_kind == ANTIPODAL), RIM, piece_kind)

    first = np.concatenate([outer_first, piece_first])
    second = np.concatenate([outer_second, piece_second])
    pair_kind = np.concatenate([np.take(family, outer_first), piece_kind]).astype(np.int64)
    # Line by line (the outermost pair sorts first: its first row is the line's start).
    by_line = np.argsort(first, kind="stable")
    return _Pairs(first[by_line], second[by_line], pair_kind[by_line], e, t * table.length[e], x, y)


def _principal_axes(table: RingTable, points: np.ndarray | None):
    """The centre (2,) and the axes (2, 2) rows minor then major, unit.

    From the points' mean and covariance when there are at least 3 finite points, else from
    the outline's area centroid and second moments (holes subtracted).
    """
    if points is not None and len(points) >= 3:
        centre = points.mean(axis=0)
        cov = np.cov(points - centre, rowvar=False)
    else:
        x0, y0 = table.x, table.y
        x1, y1 = x0 + table.dx, y0 + table.dy
        # Material-signed: +area for the exterior, -area for holes, whatever the winding.
        w = table.side[table.ring] * (x0 * y1 - x1 * y0)
        area = 0.5 * w.sum()
        if not area > 0:
            return table.origin.copy(), np.eye(2)
        cx = np.sum(w * (x0 + x1)) / (6.0 * area)
        cy = np.sum(w * (y0 + y1)) / (6.0 * area)
        sxx = np.sum(w * (x0 * x0 + x0 * x1 + x1 * x1)) / (12.0 * area)
        syy = np.sum(w * (y0 * y0 + y0 * y1 + y1 * y1)) / (12.0 * area)
        sxy = np.sum(w * (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0)) / (24.0 * area)
        cov = np.array([[sxx - cx * cx, sxy - cx * cy], [sxy - cx * cy, syy - cy * cy]])
        centre = np.array([cx, cy]) + table.origin
    _, vectors = np.linalg.eigh(cov)  # ascending eigenvalues: minor axis first
    return centre, vectors.T.copy()


def _first_of_duplicates(contacts: np.ndarray, cell: float) -> np.ndarray:
    """(K,) bool: False for a candidate with an earlier one in the same `cell`-sized cell.

    A candidate is keyed by its midpoint and by its contact difference d with the angle
    doubled, (dx^2 - dy^2, 2 dx dy) / (2 |d|): the same for d and -d, so a candidate and
    its mirror (contacts swapped) share a key, and it moves as far as a contact does when the
    pair turns. Cells rather than a radius search: a k-d tree over a few thousand 4-vectors
    costs milliseconds, the grid tens of microseconds. Two passes, on grids half a cell
    apart: symmetric outlines put many keys exactly on a cell border (0 for every axis-aligned
    or diagonal pair), where copies that differ by rounding would fall on both sides of it.
    """
    ax, ay = contacts[:, 0, 0], contacts[:, 0, 1]
    bx, by = contacts[:, 1, 0], contacts[:, 1, 1]
    dx, dy = bx - ax, by - ay
    length = np.maximum(np.sqrt(dx * dx + dy * dy), 1e-300)
    # Columns, not a (K, 4) array: numpy reduces and combines 1-D arrays several times faster.
    z = [0.5 * (ax + bx), 0.5 * (ay + by), (dx * dx - dy * dy) / (2.0 * length), dx * dy / length]
    z = [(col - col.min()) / cell for col in z]
    keep = _first_in_cells([np.floor(col + 0.5).astype(np.int64) for col in z])
    rows = np.flatnonzero(keep)
    again = _first_in_cells([np.floor(col[rows]).astype(np.int64) for col in z])
    keep[rows[~again]] = False
    return keep


def _first_in_cells(key: list[np.ndarray]) -> np.ndarray:
    """(K,) bool: True for the first row of each distinct cell; key: 4 columns (K,) of ints
    >= 0."""
    extent = [int(col.max()) + 1 for col in key]
    if float(np.prod(np.array(extent, dtype=np.float64))) < 2.0**62:  # one int per cell
        packed = ((key[0] * extent[1] + key[1]) * extent[2] + key[2]) * extent[3] + key[3]
        order = np.argsort(packed, kind="stable")  # stable: the earliest row first
        packed = packed[order]
        first = np.concatenate([[True], packed[1:] != packed[:-1]])
    else:
        stacked = np.column_stack(key)
        order = np.lexsort(stacked.T[::-1])
        stacked = stacked[order]
        first = np.concatenate([[True], np.any(stacked[1:] != stacked[:-1], axis=1)])
    keep = np.zeros(len(key[0]), dtype=bool)
    keep[order[first]] = True
    return keep
