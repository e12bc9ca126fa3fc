"""Closed triangle meshes from profiles, outlines and paths (the building blocks of
shapes.py's objects), and the footprint of a mesh seen from above (with shapely).

Meshes are (vertices (V, 3) float64, triangles (T, 3) int64), triangles counter-clockwise
seen from outside.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

SEGMENTS = 128  # around a round object: the polygon's sagitta is r * 1.2e-3 (~40 um at 3 cm)


def projected_union(vertices: np.ndarray, triangles: np.ndarray):
    """shapely Polygon: union of the x, y projections of the downward-facing triangles of a
    closed mesh (every vertical line through the solid enters it through one of them)."""
    from shapely import Polygon, unary_union

    tri = vertices[triangles][:, :, :2]  # (T, 3, 2)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    cross_z = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]  # < 0: faces down (CCW outside)
    return unary_union([Polygon(t) for t in tri[cross_z < -1e-12]]).buffer(0)


def signed_volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    v = vertices[triangles]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def outward(vertices: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flip a closed mesh's triangles if they face inwards (negative signed volume)."""
    triangles = np.asarray(triangles, np.int64)
    if signed_volume(vertices, triangles) < 0:
        triangles = triangles[:, ::-1].copy()
    return np.asarray(vertices, float), triangles


def lathe(profile: ArrayLike, segments: int = SEGMENTS) -> tuple[np.ndarray, np.ndarray]:
    """A surface of revolution about the z axis.

    profile : (P, 2) (r, z) points, metres; a point with r == 0 lies on the axis and closes
              the surface there (start and end on the axis for a closed mesh)
    returns vertices (V, 3) float64 and triangles (T, 3) int64, ring vertices exactly on
    the circles r (the polygon is inscribed: no vertex lies outside the analytic radius).
    """
    profile = np.asarray(profile, float)
    theta = 2.0 * np.pi * np.arange(segments) / segments
    cos, sin = np.cos(theta), np.sin(theta)
    ids = np.empty((len(profile), segments), np.int64)
    verts: list[np.ndarray] = []
    n = 0
    for i, (r, z) in enumerate(profile):
        if r == 0.0:  # one vertex on the axis instead of a ring of coincident ones
            ids[i] = n
            verts.append(np.array([[0.0, 0.0, z]]))
            n += 1
        else:
            ids[i] = n + np.arange(segments)
            verts.append(np.column_stack([r * cos, r * sin, np.full(segments, z)]))
            n += segments
    j = np.arange(segments)
    j1 = (j + 1) % segments
    tris = []
    for i in range(len(profile) - 1):
        a, b, c, d = ids[i, j], ids[i, j1], ids[i + 1, j1], ids[i + 1, j]
        tris += [np.column_stack([a, b, c]), np.column_stack([a, c, d])]
    t = np.concatenate(tris)
    t = t[(t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])]
    return outward(np.concatenate(verts), t)


def prism(outline: np.ndarray, height: float, z0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A vertical extrusion of a simple polygon from z0 to z0 + height.

    outline : (P, 2) counter-clockwise; the caps are fanned from vertex 0, so vertex 0 must
              see every other vertex (any convex polygon; an L starting at its inner corner)
    """
    poly = np.asarray(outline, float)
    p = len(poly)
    verts = np.vstack(
        [np.column_stack([poly, np.full(p, z0)]), np.column_stack([poly, np.full(p, z0 + height)])]
    )
    k = np.arange(1, p - 1)
    top = np.column_stack([np.full(p - 2, p), p + k, p + k + 1])
    bottom = np.column_stack([np.zeros(p - 2, np.int64), k + 1, k])
    a = np.arange(p)
    b = (a + 1) % p
    sides = np.vstack([np.column_stack([a, b, b + p]), np.column_stack([a, b + p, a + p])])
    return outward(verts, np.vstack([top, bottom, sides]))


def tube(
    path: np.ndarray, radii: np.ndarray, plane_normal, segments: int = 32
) -> tuple[np.ndarray, np.ndarray]:
    """A closed tube of circular cross-section swept along a PLANAR path, capped at both ends.

    path  : (P, 3) centre line; radii : (P,) tube radius at each path point
    plane_normal : (3,) unit normal of the path's plane (one axis of every cross-section)
    """
    path = np.asarray(path, float)
    rings = _tube_rings(path, radii, plane_normal, segments)
    p = len(path)
    verts = np.vstack([rings.reshape(-1, 3), path[0], path[-1]])
    ids = np.arange(p * segments).reshape(p, segments)
    j = np.arange(segments)
    j1 = (j + 1) % segments
    tris = []
    for i in range(p - 1):
        a, b, c, d = ids[i, j], ids[i, j1], ids[i + 1, j1], ids[i + 1, j]
        tris += [np.column_stack([a, b, c]), np.column_stack([a, c, d])]
    first, last = p * segments, p * segments + 1
    tris.append(np.column_stack([np.full(segments, first), ids[0, j1], ids[0, j]]))
    tris.append(np.column_stack([np.full(segments, last), ids[-1, j], ids[-1, j1]]))
    return outward(verts, np.concatenate(tris))


def _tube_rings(path, radii, plane_normal, segments: int) -> np.ndarray:
    """(P, S, 3) the tube's cross-section circles: at each path point, perpendicular to
    the path's tangent, S vertices from the plane normal's direction round."""
    path = np.asarray(path, float)
    radii = np.asarray(radii, float)
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    u = np.broadcast_to(np.asarray(plane_normal, float), path.shape)
    v = np.cross(tangent, u)
    phi = 2.0 * np.pi * np.arange(segments) / segments
    return path[:, None, :] + radii[:, None, None] * (
        np.cos(phi)[None, :, None] * u[:, None, :] + np.sin(phi)[None, :, None] * v[:, None, :]
    )


def circle(radius: float, n: int = 64) -> np.ndarray:
    """(n, 2) counter-clockwise polygon inscribed in the circle (vertices on it)."""
    t = 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([radius * np.cos(t), radius * np.sin(t)])


def merged(parts: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """One mesh of several closed ones (they may overlap: the renderer sees the outer
    surface, and every vertical line through the solid still enters through a face)."""
    first = np.cumsum([0] + [len(v) for v, _ in parts])
    return (np.vstack([v for v, _ in parts]), np.vstack([t + f for (_, t), f in zip(parts, first)]))


def block(x0: float, y0: float, x1: float, y1: float, z0: float, z1: float):
    """An axis-aligned box from (x0, y0, z0) to (x1, y1, z1)."""
    rect = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return prism(rect, z1 - z0, z0=z0)


# ---------------------------------------------------------------- convex pieces
# A physics engine collides each mesh geom as its convex hull, so a solid is handed over as
# pieces: (k, 3) point sets, the hull of each one convex piece, the union of the hulls the
# solid. The builders below mirror the mesh builders above (same frames, metres) and take
# their points from the same rings and outlines, so a piece's hull passes through the
# mesh's own vertices wherever the solid is convex there.

PARTS_TOL = 0.45e-3  # metres: how far a piece may miss the mesh's vertices (leave or fall short)


def _swept(profile: np.ndarray, j: np.ndarray, segments: int) -> np.ndarray:
    """(k, 3) the lathe's ring vertices of every (r, z) profile point at angle indices j
    (of `segments` round), one point for a profile point on the axis."""
    profile = np.asarray(profile, float)
    theta = 2.0 * np.pi * np.asarray(j) / segments
    off = profile[profile[:, 0] != 0.0]
    ring = np.column_stack(
        [
            np.outer(off[:, 0], np.cos(theta)).ravel(),
            np.outer(off[:, 0], np.sin(theta)).ravel(),
            np.repeat(off[:, 1], len(theta)),
        ]
    )
    axis = profile[profile[:, 0] == 0.0]
    return np.vstack([ring, np.column_stack([np.zeros((len(axis), 2)), axis[:, 1]])])


def _convex_2d(poly: np.ndarray, eps: float = 1e-12) -> bool:
    """Whether a closed (P, 2) polygon (either orientation) turns one way only."""
    d = np.roll(poly, -1, axis=0) - poly
    cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool(np.all(cross >= -eps) or np.all(cross <= eps))


def _mirror_convex(profile: np.ndarray) -> bool:
    """Whether the solid of revolution of a closed (r, z) profile (ends on the axis) is
    convex: the profile with its mirror image across the axis is a convex polygon."""
    mirror = profile[::-1] * [-1.0, 1.0]
    return _convex_2d(np.vstack([profile, mirror[1:-1]]))


def lathe_parts(
    profile: ArrayLike, segments: int = SEGMENTS, tol: float = PARTS_TOL
) -> list[np.ndarray]:
    """Convex pieces of the solid `lathe(profile, segments)` encloses, object frame, metres.

    A profile whose solid is convex (a cylinder) is one piece: the lathe's vertices. One
    that rises all the way from the axis at the bottom to the axis at the top is cut across
    at its concave corners into convex slabs (a can: body and shoulder, neck), one piece
    each. Otherwise it must be a cup: from the axis at the bottom, out and up the outside to a
    flat rim at the highest z, back down the inside to a flat inner floor, ending on the
    axis there (a bowl, a mug). Its pieces are the floor (one convex disc below the inner
    floor) and the wall in bands of the profile and sectors of angle, whose numbers are
    the fewest that keep each piece within `tol` (metres) of the wall's surface.

    A wall piece takes the mesh's own outer ring vertices (the outside is convex round the
    axis, and convex along the profile for a cup: the hull passes through them). Its
    inside, where the surface is concave, is one flat face: the chord across the band and
    the sector, moved out from the inner vertices until it cuts off as much solid as it
    adds (a chord through them would bulge into the hollow and add several per cent to
    a 4 mm wall's volume; this one keeps the mesh's volume and misses its inner vertices
    by about `tol` at most, along the surface's normal).
    """
    profile = np.asarray(profile, float)
    slabs = _slabs(profile)
    if slabs is not None:
        return [_swept(slab, np.arange(segments), segments) for slab in slabs]
    z = profile[:, 1]
    rim = np.flatnonzero(z == z.max())
    outer, inner = profile[1 : rim[0] + 1], profile[rim[-1] :][::-1]  # both bottom -> top
    z_floor = inner[0, 1]
    if (
        profile[0, 0] != 0.0
        or inner[0, 0] != 0.0
        or len(inner) < 3
        or inner[1, 1] != z_floor
        or not z_floor > profile[0, 1]
        or np.any(np.diff(outer[:, 1]) < 0)
        or np.any(np.diff(inner[1:, 1]) <= 0)
    ):
        raise ValueError("lathe_parts: the profile is neither convex nor a cup")
    ring = np.arange(segments)

    def outer_between(z0: float, z1: float) -> np.ndarray:
        """The outer profile from height z0 to z1, cut there (points on the mesh)."""
        inside = outer[(outer[:, 1] > z0) & (outer[:, 1] < z1)]
        ends = [[np.interp(h, outer[:, 1], outer[:, 0]), h] for h in (z0, z1)]
        return np.vstack([ends[0], inside, ends[1]])

    # the outside up to the inner floor (its first point: where it leaves the axis)
    below = np.vstack([outer[outer[:, 1] < z_floor], outer_between(z_floor, z_floor)[:1]])
    floor = np.vstack([profile[:1], below, [[0.0, z_floor]]])
    if not _mirror_convex(floor):
        raise ValueError("lathe_parts: the cup's floor is not convex")
    pieces = [_swept(floor, ring, segments)]

    wall = inner[1:]  # the inner profile bottom -> top, from the inner floor to the rim
    delta = 2.0 * np.pi / segments

    def chord(i: int, j: int) -> tuple[float, float, float]:
        """Inner profile points i..j replaced by one chord, moved out by `shift` (metres,
        along r) to keep the area: (shift, how far the chord is from the points along r,
        the cosine of the chord's slope: a distance along r times it is one normal to the
        chord, so a shallow stretch of the wall takes longer bands)."""
        p = wall[i : j + 1]
        rise, run = p[-1, 1] - p[0, 1], p[-1, 0] - p[0, 0]
        t = (p[:, 1] - p[0, 1]) / rise
        dev = p[:, 0] - (p[0, 0] + t * run)  # > 0: the surface is farther out than the chord
        dz = np.diff(p[:, 1])
        shift = float(np.sum((dev[1:] + dev[:-1]) / 2.0 * dz) / rise)
        return shift, float(np.max(np.abs(dev - shift))), float(rise / np.hypot(rise, run))

    # How far a chord over m mesh segments of the inner ring, its ends moved out by the
    # factor _widen(m) to keep the area, misses the ring's vertices: per metre of radius.
    # A sector wider than a quarter turn is no thin slab: m up to segments // 4.
    m_all = np.arange(1, segments // 4 + 1)
    k_all = _widen(m_all, delta)
    miss = np.maximum(k_all - 1.0, 1.0 - k_all * np.cos(m_all * delta / 2.0))

    def band_cost(i: int, j: int) -> tuple[int, float]:
        """(sectors, shift) of band i..j; sectors 0: no sector keeps it within `tol`."""
        shift, err, slope = chord(i, j)
        r = float(wall[i : j + 1, 0].max()) + shift
        # Both misses are along r at a vertex (the chord's and the sector's): they add.
        fits = m_all[(err + r * miss) * slope <= tol]
        return (-(-segments // int(fits.max())) if len(fits) else 0), shift

    # The fewest pieces: bands ending at inner profile points, chosen by dynamic programming.
    n = len(wall)
    best: list[tuple[float, int]] = [(0.0, -1)] + [(np.inf, -1)] * (n - 1)
    for i in range(n - 1):
        for j in range(i + 1, n):
            count = band_cost(i, j)[0]
            if not count:  # a longer band from i only bends more
                break
            if best[i][0] + count < best[j][0]:
                best[j] = (best[i][0] + count, i)
    if not np.isfinite(best[-1][0]):
        raise ValueError(f"lathe_parts: no band keeps the wall within {tol} m")
    bands = []
    j = n - 1
    while j > 0:
        bands.append((best[j][1], j))
        j = best[j][1]
    for i, j in bands[::-1]:
        sectors, shift = band_cost(i, j)
        edges = np.round(np.linspace(0, segments, sectors + 1)).astype(np.int64)
        side = outer_between(wall[i, 1], wall[j, 1])
        for a, b in zip(edges[:-1], edges[1:]):
            k = _widen(int(b - a), delta)
            ends = np.array([a, b])
            inside = np.column_stack([(wall[[i, j], 0] + shift) * k, wall[[i, j], 1]])
            pieces.append(
                np.vstack(
                    [_swept(side, np.arange(a, b + 1), segments), _swept(inside, ends, segments)]
                )
            )
    return pieces


def _slabs(profile: np.ndarray) -> list[np.ndarray] | None:
    """A closed (r, z) profile that rises monotonically from the axis to the axis, cut by
    horizontal lines at its concave corners: (Q, 2) profiles whose solids of revolution
    are convex; None when the profile does not rise so or a slab is not convex."""
    z = profile[:, 1]
    if profile[0, 0] != 0.0 or profile[-1, 0] != 0.0 or np.any(np.diff(z) < 0):
        return None
    d = np.diff(profile, axis=0)
    turn = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]  # < 0: a concave corner (CCW profile)
    cuts = [0, *(np.flatnonzero(turn < -1e-12) + 1), len(profile) - 1]
    slabs = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        slab = profile[a : b + 1]
        if slab[0, 0] != 0.0:
            slab = np.vstack([[0.0, slab[0, 1]], slab])
        if slab[-1, 0] != 0.0:
            slab = np.vstack([slab, [0.0, slab[-1, 1]]])
        if not _mirror_convex(slab):
            return None
        slabs.append(slab)
    return slabs


def _widen(m, delta: float):
    """Radial factor for the two end points of a chord over m (int or array) polygon
    segments of angle delta so that the triangle it closes with the axis has the m
    segments' area."""
    return np.sqrt(m * np.sin(delta) / np.sin(m * delta))


def convex_polygons(outline: np.ndarray) -> list[np.ndarray]:
    """A simple polygon ((P, 2), either orientation) as few convex polygons as a greedy
    merge finds: its constrained Delaunay triangles, neighbours joined while their union
    stays convex (the largest unions first). Each (Q, 2) counter-clockwise."""
    from shapely import MultiPoint, Polygon, constrained_delaunay_triangles

    poly = np.asarray(outline, float)
    if _convex_2d(poly):
        return [poly if Polygon(poly).exterior.is_ccw else poly[::-1]]
    pieces = [
        np.asarray(t.exterior.coords)[:-1]
        for t in constrained_delaunay_triangles(Polygon(poly)).geoms
    ]

    def joined(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        """The union of two neighbours (sharing an edge) when it is convex, else None."""
        shared = {tuple(p) for p in a} & {tuple(p) for p in b}
        if len(shared) < 2:
            return None
        hull = MultiPoint(np.vstack([a, b])).convex_hull
        area = Polygon(a).area + Polygon(b).area
        if hull.area > area * (1.0 + 1e-9):
            return None
        return np.asarray(hull.exterior.coords)[:-1]

    while True:
        unions = [
            (u, i, j)
            for i in range(len(pieces))
            for j in range(i + 1, len(pieces))
            if (u := joined(pieces[i], pieces[j])) is not None
        ]
        if not unions:
            break
        u, i, j = max(unions, key=lambda c: Polygon(c[0]).area)
        pieces = [p for k, p in enumerate(pieces) if k not in (i, j)] + [u]
    return [p if Polygon(p).exterior.is_ccw else p[::-1] for p in pieces]


def prism_parts(outline: np.ndarray, height: float, z0: float = 0.0) -> list[np.ndarray]:
    """Convex pieces of `prism(outline, height, z0)`: each convex polygon of the outline
    (convex_polygons) extruded, its (2Q, 3) corners; one piece for a convex outline."""
    return [
        np.vstack([np.column_stack([q, np.full(len(q), z)]) for z in (z0, z0 + height)])
        for q in convex_polygons(outline)
    ]


def block_parts(x0: float, y0: float, x1: float, y1: float, z0: float, z1: float) -> np.ndarray:
    """The one convex piece of `block(...)`: its (8, 3) corners."""
    rect = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return prism_parts(rect, z1 - z0, z0=z0)[0]


def tube_parts(
    path: np.ndarray, radii: np.ndarray, plane_normal, segments: int = 32, tol: float = PARTS_TOL
) -> list[np.ndarray]:
    """Convex pieces of `tube(path, radii, plane_normal, segments)`: the hulls of runs of
    consecutive rings (frustums), each run as long as the centre line stays within `tol`
    metres of its chord and the radius above the straight taper (where either fails the
    hull would bridge a concave stretch: the inside of a bend, a waist). (R*S, 3) each."""
    rings = _tube_rings(path, radii, plane_normal, segments)
    path = np.asarray(path, float)
    radii = np.asarray(radii, float)

    def bridged(i: int, j: int) -> float:
        """How far the hull of rings i..j may stand off the tube (metres)."""
        a, b = path[i], path[j]
        axis = (b - a) / np.linalg.norm(b - a)
        rel = path[i : j + 1] - a
        off = np.linalg.norm(rel - np.outer(rel @ axis, axis), axis=1)
        t = np.linspace(0.0, 1.0, j - i + 1)
        waist = np.maximum(radii[i] + t * (radii[j] - radii[i]) - radii[i : j + 1], 0.0)
        return float(np.max(off + waist))

    pieces = []
    i = 0
    while i < len(path) - 1:
        j = i + 1
        while j + 1 < len(path) and bridged(i, j + 1) <= tol:
            j += 1
        pieces.append(rings[i : j + 1].reshape(-1, 3))
        i = j
    return pieces
