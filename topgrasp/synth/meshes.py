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
    radii = np.asarray(radii, float)
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    u = np.broadcast_to(np.asarray(plane_normal, float), path.shape)
    v = np.cross(tangent, u)
    phi = 2.0 * np.pi * np.arange(segments) / segments
    rings = path[:, None, :] + radii[:, None, None] * (
        np.cos(phi)[None, :, None] * u[:, None, :] + np.sin(phi)[None, :, None] * v[:, None, :]
    )  # (P, S, 3)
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
