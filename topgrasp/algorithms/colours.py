"""Touching objects that geometry cannot tell apart, told apart by their colours.

Two boxes of one height standing flush side by side, or a box stacked flush on another of
the same footprint, make one box's shape: no crease, no neck, no step lies between them. What
often differs is their colours. So a cluster is cut by a plane where the colours on its two
sides have nothing in common. The plane is level (a box on a box) or upright along one of
the sides of the cluster's footprint (objects stand upright on the table, and the face
between two flush boxes is parallel to their sides).

What is printed on one object does not cut it, because on either side of any such plane the
object's own colour is seen: a logo or stripes lie on the object's colour, and a label band
round a tin has the tin's colour above and below it. A lid, a cap or a printed rim has no
colour in common with the rest either, but it is thinner than an object (MIN_THICKNESS); so
is the edge of a tin's label seen from the side. An object printed in two halves of two
colours is cut: from one view it looks like two boxes standing flush.

Colour here is chromaticity, r / (r + g + b) and g / (r + g + b): the faces of one box are lit
differently and differ in brightness, not in chromaticity. Dark points say little about it
and are left out of the comparison; every point goes to its side of the plane. The pieces are
cut again in the same way, so three flush boxes come apart too.
"""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.columns import in_frame
from topgrasp.algorithms.support import convex_hull

DARK = 60  # r + g + b below this: too dark for its chromaticity to mean much
CHROMA_BIN = 0.025  # chromaticities this close are one colour (a sensor's colour noise)
UNIFORM = 0.015  # chromaticity spread (std) below which a cluster is one colour
MAX_SHARED = 0.05  # the colours of the two sides share at most this (histogram intersection)
MIN_SHARE = 0.1  # each piece holds at least this share of the cluster
MIN_THICKNESS = 0.025  # metres: each piece reaches this far from the plane (an object's size)
CUTS = 41  # cut positions tried along each direction
MAX_PIECES = 4


def split_by_colour(
    points: np.ndarray,
    colors: np.ndarray,
    clusters: list[np.ndarray],
    table_frame: np.ndarray,
    min_points: int,
) -> list[np.ndarray]:
    """Each cluster (rows of (N, 3) points, `colors` (N, 3) uint8; `table_frame` 4x4, z up),
    or its pieces where a level or upright plane has colours in common on neither side
    (above), each piece of at least `min_points` points."""
    out = []
    for rows in clusters:
        smallest = max(min_points, int(MIN_SHARE * len(rows)))
        todo, done = [rows], []
        while todo and len(todo) + len(done) < MAX_PIECES:
            piece = todo.pop()
            side = _cut(
                in_frame(np.take(points, piece, axis=0), table_frame, 3),
                np.take(colors, piece, axis=0),
                smallest,
            )
            if side is None:
                done.append(piece)
            else:
                todo += [piece[side], piece[~side]]
        out += done + todo
    return out


def _cut(local: np.ndarray, colors: np.ndarray, smallest: int) -> np.ndarray | None:
    """(P,) bool: one side of the plane whose two sides share the fewest colours, if they
    share at most MAX_SHARED and each holds `smallest` points or more; else None.
    `local` (P, 3): the points in the table's frame."""
    rgb = colors.astype(float)
    total = rgb.sum(axis=1)
    bright = total >= DARK
    if bright.sum() < 2 * smallest:
        return None
    chroma = rgb[bright, :2] / total[bright, None]
    if max(np.std(chroma[:, 0]), np.std(chroma[:, 1])) < UNIFORM:
        return None
    bins = np.floor(chroma / CHROMA_BIN).astype(np.int64)
    colour = np.unique(bins[:, 0] * 1000 + bins[:, 1], return_inverse=True)[1].ravel()
    n_colours = colour.max() + 1
    best, side = MAX_SHARED, None
    for normal in _directions(local):
        t = local @ normal
        ordered = np.sort(t)  # the quantiles of sorted values take a third of the time
        cuts = np.quantile(ordered, np.linspace(MIN_SHARE, 1 - MIN_SHARE, CUTS))
        # each colour's points at or below each cut (row j: t <= cuts[j]), and above it
        below = np.cumsum(
            np.bincount(
                np.searchsorted(cuts, t[bright]) * n_colours + colour,
                minlength=(CUTS + 1) * n_colours,
            ).reshape(CUTS + 1, n_colours),
            axis=0,
        )[:-1]
        above = np.bincount(colour, minlength=n_colours) - below
        n_below = np.searchsorted(ordered, cuts, side="right")
        ok = (
            (n_below >= smallest)
            & (len(t) - n_below >= smallest)
            & (np.minimum(t.max() - cuts, cuts - t.min()) >= MIN_THICKNESS)
            & (below.sum(axis=1) > 0)
            & (above.sum(axis=1) > 0)
        )
        if not ok.any():
            continue
        # histogram intersection: 0 when no colour is on both sides
        shared = np.minimum(
            below / np.maximum(below.sum(axis=1, keepdims=True), 1),
            above / np.maximum(above.sum(axis=1, keepdims=True), 1),
        ).sum(axis=1)
        j = np.flatnonzero(ok)[np.argmin(shared[ok])]
        if shared[j] < best:
            best, side = shared[j], t > cuts[j]
    return side


def _directions(local: np.ndarray) -> list[np.ndarray]:
    """The unit normals of the planes tried: level, and upright along each side of the
    minimum-area rectangle around the footprint."""
    import shapely

    out = [np.array([0.0, 0.0, 1.0])]
    # the rectangle from the hull: the same, and far fewer points (GEOS's hull: Qhull's
    # set-up alone took longer)
    hull = convex_hull(local[:, :2])
    if shapely.get_type_id(hull) != shapely.GeometryType.POLYGON:  # all on a line
        return out
    rect = shapely.minimum_rotated_rectangle(hull)
    for edge in np.diff(np.asarray(rect.exterior.coords)[:3], axis=0):
        length = np.linalg.norm(edge)
        if length > 0:
            out.append(np.r_[edge / length, 0.0])
    return out
