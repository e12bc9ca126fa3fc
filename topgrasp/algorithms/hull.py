"""The 2-D outline of a top surface: one valid shapely Polygon, holes kept.

Four backends, all taking the top surface's points projected into its own plane:

- ``"alphashape"``: the `alphashape` library, called exactly as the report did
  (``alphashape.alphashape(points, alpha)``). The library keeps a Delaunay triangle when its
  circumradius is < 1/alpha, so the report's alpha = 0.01 (1/m) keeps everything up to a
  100 m circumradius: in practice a convex hull. It also fills every hole (it unions all the
  faces `polygonize` finds, and a hole is one of them), and it loops over the triangles in
  Python, so it is slow (about 0.3 s for 3,000 points); it is kept as the faithful backend.
- ``"pcl"``: PCL ConcaveHull semantics: `radius` (what PCL calls alpha) is the largest
  circumradius (metres) of a kept Delaunay triangle; the outline is the union of the kept
  triangles. The report used 0.1 m, which fills a bowl's hollow (its radius is below 0.1 m);
  a few times the point spacing (e.g. 0.006 m) follows concavities and keeps holes.
- ``"concave"``: ``shapely.concave_hull(..., ratio, allow_holes=True)``. Its ratio is relative
  to the range of Delaunay edge lengths of each surface, not a length, so one value does not
  suit every shape: below ~0.25 a small, dense, noisy convex lid gets spurious pinholes and
  loses area; above ~0.3 a thin rim or a deep notch starts to fill.
- ``"convex"``: the convex hull.

When a backend yields several pieces (noise islands, or a shape pinched at a vertex), only
the largest by area is kept. The exterior ring is counter-clockwise, holes clockwise.
"""

from __future__ import annotations

import warnings

import numpy as np
import shapely
from scipy.spatial import Delaunay, QhullError
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from topgrasp.model import Failed

BACKENDS = ("alphashape", "pcl", "concave", "convex")

# The values the report used, taken when the caller passes None: alphashape's alpha (1/m)
# and PCL's largest circumradius (m).
REPORT_ALPHA = 0.01
REPORT_RADIUS = 0.1

DEFAULT_RATIO = 0.3

# Relative to the squared extent of the points: below this the points span no area.
_DEGENERATE_AREA = 1e-9


def outline(
    points2d: np.ndarray,
    backend: str,
    *,
    radius: float | None = None,
    alpha: float | None = None,
    ratio: float = DEFAULT_RATIO,
) -> Polygon | Failed:
    """The outline of a top surface.

    points2d : (K, 2) float64, the surface's points in its plane (metres)
    backend  : one of BACKENDS
    radius   : "pcl": the largest circumradius of a kept triangle (m); None takes the
               report's REPORT_RADIUS; ignored by the others
    alpha    : "alphashape": the library's alpha (1/m); None takes the report's
               REPORT_ALPHA; ignored by the others
    ratio    : "concave": shapely's ratio, 0 (most concave) .. 1 (convex hull)
    Returns one valid Polygon (exterior counter-clockwise, holes kept, the largest piece when
    the backend gives several), or Failed for fewer than 3 points, non-finite coordinates,
    collinear or coincident points, or an empty result.
    Raises ValueError for an unknown backend, a non-positive radius or alpha (for the backend
    that reads it), or a ratio outside [0, 1]
    (these are configuration mistakes, not estimation failures).
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown hull backend {backend!r}; valid: {', '.join(BACKENDS)}")
    radius = REPORT_RADIUS if radius is None else radius
    alpha = REPORT_ALPHA if alpha is None else alpha
    if backend == "pcl" and not radius > 0:
        raise ValueError(f"radius must be > 0 for the 'pcl' backend, got {radius!r}")
    if backend == "alphashape" and not alpha > 0:
        raise ValueError(f"alpha must be > 0 for the 'alphashape' backend, got {alpha!r}")
    if backend == "concave" and not 0.0 <= ratio <= 1.0:
        raise ValueError(f"ratio must be in [0, 1], got {ratio!r}")

    pts = np.asarray(points2d, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points2d must be (K, 2), got shape {pts.shape}")
    if len(pts) < 3:
        return Failed(f"only {len(pts)} points, an outline needs 3")
    if not np.isfinite(pts).all():
        return Failed("non-finite coordinates in the points")

    # The convex hull is needed anyway to reject degenerate input before Qhull sees it
    # (Qhull raises on flat input), and it is the "convex" result itself. GEOS takes the
    # hull of a geometry's coordinates whatever its type, and one LineString through the
    # points costs a tenth of a MultiPoint (one Point geometry per point).
    hull = shapely.convex_hull(shapely.linestrings(pts))
    extent = float(np.ptp(pts, axis=0).max())
    if hull.geom_type != "Polygon" or hull.area <= _DEGENERATE_AREA * extent**2:
        return Failed("degenerate points: collinear or coincident, they enclose no area")

    if backend == "convex":
        shape = hull
    elif backend == "concave":
        shape = shapely.concave_hull(shapely.multipoints(pts), ratio=ratio, allow_holes=True)
    elif backend == "pcl":
        shape = _pcl_concave_hull(pts, float(radius))
        if isinstance(shape, Failed):
            return shape
    else:
        import alphashape  # it imports trimesh (~0.3 s), and only this backend needs it

        try:
            with warnings.catch_warnings():
                # The library's own deprecations (numpy.bmat; logging.warn for a flat
                # triangle) are not the caller's concern.
                warnings.simplefilter("ignore", PendingDeprecationWarning)
                warnings.simplefilter("ignore", DeprecationWarning)
                shape = alphashape.alphashape(pts, float(alpha))
        except QhullError as e:
            return Failed(f"Delaunay triangulation failed ({str(e).splitlines()[0]})")
    return _largest_polygon(shape)


def _pcl_concave_hull(pts: np.ndarray, radius: float):
    """Union of the Delaunay triangles of circumradius <= radius, as PCL's ConcaveHull (with
    alpha = radius) keeps.

    Built from the kept triangles' boundary edges (used by exactly one kept triangle) with
    `polygonize`, several times faster than unioning thousands of triangles. Polygonize
    returns every face those edges bound, material and holes alike; a face is material when
    its counter-clockwise exterior runs along a boundary edge in the direction that has the
    kept triangle on its left (each face is all kept triangles or none, since kept and
    dropped triangles only meet across boundary edges).
    """
    try:
        tri = Delaunay(pts)
    except QhullError as e:
        return Failed(f"Delaunay triangulation failed ({str(e).splitlines()[0]})")
    simplices = tri.simplices
    # Per coordinate, on 1-D columns: numpy gathers and combines them several times faster
    # than rows of (T, 2) arrays (the same arithmetic, so the same values).
    x, y = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    i0, i1, i2 = (np.ascontiguousarray(simplices[:, i]) for i in range(3))
    ax, ay = x[i0], y[i0]
    abx, aby, acx, acy = x[i1] - ax, y[i1] - ay, x[i2] - ax, y[i2] - ay
    bcx, bcy = x[i1] - x[i2], y[i1] - y[i2]
    cross = abx * acy - aby * acx
    edge_product = (
        np.sqrt(bcx * bcx + bcy * bcy)
        * np.sqrt(acx * acx + acy * acy)
        * np.sqrt(abx * abx + aby * aby)
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        circumradius = edge_product / (2.0 * np.abs(cross))  # R = abc / (4 * area)
    keep = (cross != 0) & (circumradius <= radius)
    if not keep.any():
        return Failed(f"no Delaunay triangle has a circumradius <= radius = {radius:g} m")

    rows = np.flatnonzero(keep)
    kept, across = simplices[rows], tri.neighbors[rows]  # neighbour k is opposite vertex k
    clockwise = cross[rows] < 0
    kept[clockwise] = kept[clockwise][:, [0, 2, 1]]
    across[clockwise] = across[clockwise][:, [0, 2, 1]]
    # Directed edges of counter-clockwise triangles: the triangle lies on each edge's left.
    directed = np.concatenate([kept[:, [0, 1]], kept[:, [1, 2]], kept[:, [2, 0]]])
    beyond = np.concatenate([across[:, 2], across[:, 0], across[:, 1]])
    # A boundary edge has no kept triangle across it (-1: none at all). The triangulation's
    # neighbours say so directly, where counting each edge's uses would sort all 3T edges.
    open_edge = (beyond < 0) | ~keep[np.maximum(beyond, 0)]
    boundary = directed[open_edge]
    # Listed by undirected edge (a boundary edge's key is unique): the order polygonize
    # gets its lines in decides where the rings start.
    n = len(pts)
    boundary = boundary[np.argsort(boundary.min(axis=1) * n + boundary.max(axis=1))]
    start_x, start_y = x[boundary[:, 0]], y[boundary[:, 0]]
    end_x, end_y = x[boundary[:, 1]], y[boundary[:, 1]]
    lines = shapely.linestrings(pts[boundary])
    faces = shapely.get_parts(shapely.polygonize(lines))
    if len(faces) == 0:
        return Failed("the kept triangles bound no face")

    # Qhull makes no two vertices of one point (duplicates are left out as coplanar), so
    # a face's first edge is matched by its coordinates.
    material = []
    for face in faces:
        ring = shapely.get_coordinates(orient(face, sign=1.0).exterior)
        material.append(
            bool(
                np.any(
                    (start_x == ring[0, 0])
                    & (start_y == ring[0, 1])
                    & (end_x == ring[1, 0])
                    & (end_y == ring[1, 1])
                )
            )
        )
    return shapely.multipolygons(faces[np.asarray(material, dtype=bool)])


def _largest_polygon(shape) -> Polygon | Failed:
    """The largest polygon of any geometry, made valid, oriented; Failed when there is none."""
    if shape is None or shape.is_empty:
        return Failed("the hull is empty")
    if not shape.is_valid:
        shape = shapely.make_valid(shape, method="structure", keep_collapsed=False)
    polygons = []
    pending = [shape]
    while pending:  # collections may nest (make_valid can return them)
        geom = pending.pop()
        if geom.geom_type == "Polygon":
            if not geom.is_empty and geom.area > 0:
                polygons.append(geom)
        elif geom.geom_type in ("MultiPolygon", "GeometryCollection"):
            pending.extend(shapely.get_parts(geom))
    if not polygons:
        return Failed(f"the hull has no area (the backend gave a {shape.geom_type})")
    best = max(polygons, key=lambda p: p.area)
    return orient(best, sign=1.0)
