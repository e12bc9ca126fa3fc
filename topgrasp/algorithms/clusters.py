"""Euclidean cluster extraction (PCL's EuclideanClusterExtraction), exact and fast.

The clusters are the connected components of the graph that joins points closer than the
tolerance. Listing every such pair (a million on a 640x480 scan at 1.5 cm) is what makes
PCL's and a naive scipy version slow, and most pairs are redundant. So:

1. Points are binned into cubic cells of edge tolerance / sqrt(3): any two points in one
   cell are within the tolerance, so each cell is connected.
2. Cells whose first points lie within the tolerance are connected too (those two points
   are a witness). Their connected components are groups of cells that certainly belong
   to one cluster each.
3. Two groups belong to one cluster exactly when some point of one lies within the
   tolerance of some point of the other; only groups whose bounding boxes come that close
   are checked, with a k-d tree, and joined by union-find.

The result is exactly the components of the full graph, from a few thousand cells instead
of a million pairs.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from topgrasp.algorithms.columns import column_max, column_min, finite_rows, in_frame, row_norms
from topgrasp.algorithms.sorting import key_runs, stable_argsort
from topgrasp.algorithms.support import bounds, convex_hull, hull_cells, seen_beneath, table_cells


def euclidean_clusters(
    points: np.ndarray, tolerance: float, min_points: int, max_points: int
) -> list[np.ndarray]:
    """Groups of (N, 3) points connected by gaps of at most `tolerance` metres.

    Returns the rows of each cluster with min_points <= size <= max_points, sorted, largest
    cluster first (ties by first row), so object ids do not depend on library internals.
    """
    if len(points) == 0:
        return []
    cells = np.floor((points - column_min(points)) * (np.sqrt(3.0) / tolerance)).astype(np.int64)
    span = column_max(cells) + 1  # one key per cell, ordered as the cells' rows: 1-D unique
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]  # is 5x faster
    order, starts = key_runs(keys)
    first = order[starts]
    part = _components(
        len(first),
        pairs_within(np.take(points, first, axis=0), tolerance),
    )
    labels = np.empty(len(points), np.int64)
    labels[order] = np.repeat(part, np.diff(np.r_[starts, len(points)]))  # each cell's part
    labels = _join_close_groups(points, labels, tolerance)
    kept = [g for g in _groups(labels) if min_points <= len(g) <= max_points]
    kept.sort(key=lambda g: (-len(g), g[0]))
    return kept


def pairs_within(points: np.ndarray, distance: float) -> np.ndarray:
    """(M, 2) rows i < j of (N, 3) points at most `distance` apart, in no particular order
    (what uses them does not depend on it). The k-d tree built by sliding midpoints, not
    medians, and not compacted: half the build time (8,700 points: 1.7 -> 0.9 ms), the same
    pairs."""
    tree = cKDTree(points, balanced_tree=False, compact_nodes=False)
    return tree.query_pairs(distance, output_type="ndarray")


def _components(n: int, pairs: np.ndarray) -> np.ndarray:
    # The graph as CSR, its rows grouped by a radix sort: from COO, scipy sorts each row's
    # columns first (1.7 of the 4 ms on the crease search's 63,000 pairs), which the labels
    # (numbered by their lowest node) do not depend on.
    order = stable_argsort(pairs[:, 0])
    indptr = np.zeros(n + 1, np.intp)
    np.cumsum(np.bincount(pairs[:, 0], minlength=n), out=indptr[1:])
    graph = csr_array((np.ones(len(pairs)), np.take(pairs[:, 1], order), indptr), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _groups(labels: np.ndarray) -> list[np.ndarray]:
    """Sorted rows of each label."""
    order, starts = key_runs(labels)
    return np.split(order, starts[1:])


def _join_close_groups(points, labels, tolerance) -> np.ndarray:
    """Labels with every two groups that have a pair of points within `tolerance` merged."""
    groups = _groups(labels)
    if len(groups) == 1:
        return labels
    flat = [np.take(points, g, axis=0) for g in groups]
    lo, hi = np.array([column_min(p) for p in flat]), np.array([column_max(p) for p in flat])
    gap = np.maximum(0.0, np.maximum(lo[:, None] - hi[None], lo[None] - hi[:, None]))
    near = np.triu((gap**2).sum(axis=2) <= tolerance**2, k=1)
    parent = np.arange(len(groups))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    trees: dict[int, cKDTree] = {}
    for i, j in zip(*np.nonzero(near)):
        ri, rj = root(i), root(j)
        if ri == rj:
            continue
        big, small = (i, j) if len(groups[i]) >= len(groups[j]) else (j, i)
        if big not in trees:
            trees[big] = cKDTree(flat[big])
        distance, _ = trees[big].query(flat[small], distance_upper_bound=tolerance)
        if np.isfinite(distance).any():
            parent[ri] = rj
    roots = np.array([root(i) for i in range(len(groups))])
    out = np.empty_like(labels)
    for g, r in zip(groups, roots):
        out[g] = r
    return out


# --------------------------------------------------------------------------- creases

# Objects that touch (a box on a box, tins side by side) make one Euclidean cluster. Where two
# touching surfaces meet, the surface folds inwards: a concave crease, which a single convex
# object's outside never has (its edges fold outwards), in the spirit of LCCP (Stein et al.,
# "Object partitioning using local convexity", CVPR 2014). So: cut the cluster along its
# sharp concave creases and keep the large pieces apart. The inside of a container (a bowl's
# or a mug's inner wall and bottom) is concave too, and noisy normals at a thin rim can fold
# it away from the outside; such a piece lies within the other's footprint and no higher, or
# has its top level with the other's and meets it there (the rim), and stays with it.
CREASE_SPACING = 0.005  # the creases are looked for on a grid this coarse (metres): 4x fewer
#                         points than the 3 mm cloud, and less noise in the normals
NORMAL_RADIUS = 2.0 * CREASE_SPACING  # metres: the neighbourhood each normal is fitted to
INSIDE_SHARE = 0.8  # a piece is in a container when this share of it is within its footprint
LEVEL = 0.01  # metres: tops this close are level (a container's inside is not above its top)
RIM = 0.02  # metres: a container's walls meet within this band below their tops
TOP_PERCENTILE = 98
# (split_at_creases' `hangs`) A whole object resting on its foot shows the table beneath only
# where it overhangs (a third of a bowl), a mug's handle over half of it.
HANG_GAP = 0.01  # metres
HANG_SHARE = 0.5


def crease_pieces(
    points: np.ndarray, normals: np.ndarray, pairs: np.ndarray, max_angle: float
) -> tuple[np.ndarray, np.ndarray]:
    """The pieces of (N, 3) points once their sharp concave creases are cut out.

    Two neighbours (a row of `pairs`, (M, 2)) whose normals (unit, towards the sensor) differ
    by more than `max_angle` degrees meet at a concave crease when
    (n_i - n_j) . (p_i - p_j) < 0 (their normals turn towards each other); both are crease
    points. The pieces are the connected components of the other points' neighbour pairs.

    Returns piece : (N,) int64, the piece of each point, -1 on a crease; and across : (K, 2)
    the pairs of pieces a crease lies between (both touch one connected run of crease
    points). Pieces apart without a crease between them are merely apart (a gap in the
    scan), not cut.
    """
    n = len(points)
    i, j = pairs[:, 0], pairs[:, 1]
    ni, nj = np.take(normals, i, axis=0), np.take(normals, j, axis=0)
    sharp = np.flatnonzero(np.einsum("ij,ij->i", ni, nj) < np.cos(np.radians(max_angle)))
    si, sj = i[sharp], j[sharp]  # few: the fold test only for them
    folds_in = np.einsum("ij,ij->i", ni[sharp] - nj[sharp], points[si] - points[sj]) < 0
    crease = np.zeros(n, bool)
    crease[si[folds_in]] = True
    crease[sj[folds_in]] = True
    piece = _components(n, np.compress(~crease[i] & ~crease[j], pairs, axis=0))
    piece[crease] = -1
    run = _components(n, np.compress(crease[i] & crease[j], pairs, axis=0))  # crease runs
    edge = crease[i] != crease[j]  # a crease point next to a piece's point
    on = np.where(crease[i[edge]], i[edge], j[edge])
    off = np.where(crease[i[edge]], j[edge], i[edge])
    touching = np.unique(np.c_[run[on], piece[off]], axis=0)  # (crease run, piece), by run
    groups = np.split(touching[:, 1], np.flatnonzero(np.diff(touching[:, 0])) + 1)
    across = [np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2) for g in groups if len(g) > 1]
    across = np.concatenate(across) if across else np.zeros((0, 2), np.int64)
    return piece, np.unique(across[across[:, 0] < across[:, 1]], axis=0)


def split_at_creases(
    points: np.ndarray,
    clusters: list[np.ndarray],
    table_frame: np.ndarray,
    table_xy: np.ndarray,
    tolerance: float,
    radius: float,
    max_angle: float,
    min_points: int,
    min_share: float,
) -> list[np.ndarray]:
    """The objects in Euclidean `clusters` (rows of (N, 3) points standing on the table,
    `table_frame` 4x4 with z up, `table_xy` its points in it, found with `tolerance`): each
    cluster, or its pieces.

    The creases (`crease_pieces`) are found on a CREASE_SPACING grid, over all clusters at
    once (no pair of points within `radius` spans two clusters). In each cluster, pieces of
    at least `min_points` points and `min_share` of it are objects, except that pieces join
    (`_joinable`) when one stands on nothing (a mug's handle), when no crease lies between
    them and a gap within `tolerance` does, or when one is the inside of the other, a
    container; every other point goes to the object of its nearest grid point.
    """
    from topgrasp.algorithms.voxels import voxel_representatives

    rows = np.concatenate(clusters) if clusters else np.zeros(0, np.int64)
    # (np.take and np.compress: numpy's fancy and boolean indexing of (N, k) rows take 2 to
    # 10 times as long; the same rows)
    flat = np.take(points, rows, axis=0)
    grid = rows[voxel_representatives(flat, CREASE_SPACING)] if len(rows) else rows
    if len(grid) < 4:
        return list(clusters)
    piece_of = np.full(len(points), -1, np.int64)
    on = np.take(points, grid, axis=0)
    wide = pairs_within(on, max(radius, NORMAL_RADIUS))
    step = np.take(on, wide[:, 0], axis=0) - np.take(on, wide[:, 1], axis=0)
    length2 = np.einsum("ij,ij->i", step, step)
    normals = surface_normals(on, np.compress(length2 <= NORMAL_RADIUS**2, wide, axis=0))
    piece_of[grid], across = crease_pieces(
        on, normals, np.compress(length2 <= radius**2, wide, axis=0), max_angle
    )
    cut = {tuple(pair) for pair in across.tolist()}
    on_grid = np.zeros(len(points), bool)
    on_grid[grid] = True
    local = np.zeros_like(points)  # x, y on the table, z up (for the clusters' rows only)
    local[rows] = in_frame(flat, table_frame, 3)
    cells = None  # where the table is seen, found once a piece might hang

    def hangs(piece: np.ndarray) -> bool:
        """A piece that reaches no lower than HANG_GAP above the table, with the table seen
        beneath HANG_SHARE of it, hangs from the piece it was cut from (a mug's handle)."""
        nonlocal cells
        if piece[:, 2].min() <= HANG_GAP:
            return False
        if cells is None:
            cells = table_cells(table_xy, bounds(local[rows, :2]))
        return seen_beneath(piece[:, :2], piece[:, 2], cells) >= HANG_SHARE

    out = []
    for cluster in clusters:
        grid_rows = cluster[on_grid[cluster]]
        pieces, counts = np.unique(piece_of[grid_rows], return_counts=True)
        size = counts * (len(cluster) / len(grid_rows))  # in cluster points
        large = pieces[(pieces >= 0) & (size >= max(min_points, min_share * len(cluster)))]
        if len(large) < 2:
            out.append(cluster)
            continue
        owner = piece_of[cluster]
        in_core = np.isin(owner, large)  # (the other grid points, and the rest, are -1)
        core, rest = cluster[in_core], cluster[~in_core]
        # a core point's nearest core point is itself: only the rest are looked up
        owner[~in_core] = owner[in_core][
            cKDTree(np.take(local, core, axis=0)).query(np.take(local, rest, axis=0))[1]
        ]
        out += _objects_of(
            {k: cluster[owner == k] for k in large}, local, hangs, cut, tolerance, radius
        )
    return out


def _objects_of(
    pieces: dict, local: np.ndarray, hangs, cut: set, tolerance: float, radius: float
) -> list[np.ndarray]:
    """A cluster's objects (sorted rows) from its large pieces {piece id: rows}: pieces that
    are one object (`_one_object`) joined, one pair at a time, until none is left to join."""
    objects = [(rows, {k}) for k, rows in pieces.items()]  # rows, and the pieces in them
    while (pair := _joinable(objects, local, hangs, cut, tolerance, radius)) is not None:
        (rows_a, of_a), (rows_b, of_b) = objects[pair[0]], objects[pair[1]]
        objects[pair[1]] = (np.sort(np.concatenate([rows_b, rows_a])), of_a | of_b)
        del objects[pair[0]]
    return [rows for rows, _ in objects]


def _joinable(objects, local, hangs, cut, tolerance, radius) -> tuple[int, int] | None:
    """(a, b): the first object that belongs to object b: one that hangs (a mug's handle
    cut off at its crease) to the nearest, then, lowest top first, by `_one_object`; None
    if none."""
    pieces = [np.take(local, rows, axis=0) for rows, _ in objects]
    for a, piece in enumerate(pieces if len(pieces) > 1 else ()):
        if hangs(piece):
            near = [cKDTree(p).query(piece)[0].min() for k, p in enumerate(pieces) if k != a]
            b = int(np.argmin(near))
            return a, b + (b >= a)
    for a in sorted(range(len(objects)), key=lambda k: _top(pieces[k])):
        for b in range(len(objects)):
            if b == a:
                continue
            creased = any(
                (min(x, y), max(x, y)) in cut for x in objects[a][1] for y in objects[b][1]
            )
            if _one_object(pieces[a], pieces[b], creased, tolerance, radius):
                return a, b
    return None


def _one_object(
    a: np.ndarray, b: np.ndarray, creased: bool, tolerance: float, radius: float
) -> bool:
    """Whether piece `a` (table-frame points, z up) belongs to piece `b`'s object: no crease
    lies between them (`creased`) and a gap of at most `tolerance` does (a stripe the sensor
    missed); or `a` is the inside of container `b` (within its footprint, not above its
    top); or the two are the inner and outer walls of one (their tops level, and meeting
    near them: a rim)."""
    import shapely

    if not creased and _nearest(a, b, tolerance) <= tolerance:
        return True
    top_a, top_b = _top(a), _top(b)
    if top_a > top_b + LEVEL:
        return False
    footprint = convex_hull(b[:, :2])  # a flat one contains nothing
    if np.mean(shapely.contains_xy(footprint, *a[:, :2].T)) >= INSIDE_SHARE:
        return True
    if top_a < top_b - LEVEL:
        return False
    rim_a = np.compress(a[:, 2] > top_a - RIM, a, axis=0)
    rim_b = np.compress(b[:, 2] > top_b - RIM, b, axis=0)
    return bool(_nearest(rim_a, rim_b, 2 * radius) <= 2 * radius)


def _nearest(a: np.ndarray, b: np.ndarray, within: float) -> float:
    """The smallest distance from a point of `a` to one of `b` when it is at most `within`
    (else one larger): the k-d tree gives up on a point's search once nothing that near
    is left (twice `within`, so that a distance of `within` itself is never cut off)."""
    return float(cKDTree(b).query(a, distance_upper_bound=2 * within)[0].min())


def _top(points: np.ndarray) -> float:
    """The height of a piece's top: a high percentile, not the maximum, which a few stray
    points of a stereo or Kinect scan set."""
    return float(np.percentile(points[:, 2], TOP_PERCENTILE))


def surface_normals(points: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """(N, 3) unit normals of (N, 3) points, turned towards the sensor at the origin: the
    least principal axis of each point's neighbourhood (itself and its partners in `pairs`,
    (M, 2)), from the 3x3 covariances in closed form.

    Open3D's estimate_normals does the same, but importing Open3D costs a `topgrasp detect`
    0.8 s and 140 MiB, more than the whole rest of the run.
    """
    n = len(points)
    centred = points - points.mean(axis=0)  # small numbers: no cancellation in E[xx] - E[x]^2
    # neighbourhood sums as one sparse product: (point x neighbour) ones times per-point
    # moments [1, x, y, z, xx, xy, xz, yy, yz, zz]
    at = np.concatenate([pairs[:, 0], pairs[:, 1], np.arange(n)])
    of = np.concatenate([pairs[:, 1], pairs[:, 0], np.arange(n)])
    x, y, z = centred.T
    moments = np.stack([np.ones(n), x, y, z, x * x, x * y, x * z, y * y, y * z, z * z], axis=1)
    # The CSR built directly, each row's neighbours in order by one sort of row * n + column
    # (COO's tocsr sorts them row by row: 4.1 -> 2.4 ms on clutter_s1's 63,000 pairs); the
    # product sums them in that order, so the sums are the same.
    cell = at * n + of
    cell.sort()
    indptr = np.zeros(n + 1, np.intp)
    np.cumsum(np.bincount(at, minlength=n), out=indptr[1:])
    graph = csr_array((np.ones(len(cell)), cell % n, indptr), shape=(n, n))
    sums = graph @ moments
    e = sums / sums[:, :1]  # means over each neighbourhood
    mean = e[:, 1:4]
    second = e[:, [4, 5, 6, 5, 7, 8, 6, 8, 9]].reshape(n, 3, 3)
    normals = _least_axis(second - mean[:, :, None] * mean[:, None, :])
    flip = np.einsum("ij,ij->i", normals, points) > 0  # pointing away from the origin
    np.negative(normals, out=normals, where=flip[:, None])
    return normals


def _least_axis(cov: np.ndarray) -> np.ndarray:
    """(N, 3) unit eigenvectors of the smallest eigenvalue of (N, 3, 3) symmetric matrices:
    the eigenvalue by the trigonometric closed form of the characteristic cubic, the vector
    as the longest cross product of two rows of (cov - value I)."""
    q = ((cov[:, 0, 0] + cov[:, 1, 1]) + cov[:, 2, 2]) / 3  # the trace (np.trace's sum)
    shifted = cov - q[:, None, None] * np.eye(3)
    p = np.sqrt(np.einsum("nij,nij->n", shifted, shifted) / 6)
    safe = np.where(p > 0, p, 1.0)
    r = np.linalg.det(shifted / safe[:, None, None]) / 2
    phi = np.arccos(np.clip(r, -1.0, 1.0)) / 3
    smallest = q + 2 * p * np.cos(phi + 2 * np.pi / 3)
    # The rows' cross products entry by entry: numpy's (N, 3) products and norms go three
    # values at a time (the same sums, in the same order, as np.cross and np.linalg.norm).
    (a, b, c), (_, d, e), (_, _, f) = (cov[:, i].T for i in range(3))
    rows = ((a - smallest, b, c), (b, d - smallest, e), (c, e, f - smallest))
    best, length = np.zeros((len(cov), 3)), np.zeros(len(cov))
    for (u0, u1, u2), (v0, v1, v2) in ((rows[0], rows[1]), (rows[0], rows[2]), (rows[1], rows[2])):
        cross = np.stack([u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0], axis=1)
        norm = np.sqrt(
            (cross[:, 0] * cross[:, 0] + cross[:, 1] * cross[:, 1]) + cross[:, 2] * cross[:, 2]
        )
        longer = norm > length  # of equally long ones, the first
        np.copyto(best, cross, where=longer[:, None])
        np.copyto(length, norm, where=longer)
    # no plane (a point alone, or all neighbours on a line): no direction; say "up the view"
    return np.where(
        length[:, None] > 0,
        best / np.where(length > 0, length, 1.0)[:, None],
        np.array([0.0, 0.0, -1.0]),
    )


# --------------------------------------------------------------------------- footprints

# Objects of one height that touch (tins rim to rim, a box against a can) meet in no crease
# on top: their tops are one level surface. Seen from above, though, their footprint is two
# round or square shapes joined by a neck narrower than either: a single object is rarely
# so pinched. So the footprint (the points projected onto the table) is cut where it
# narrows to less than NECK_RATIO of the width on both sides, as a watershed of its distance
# transform would, and the cut follows the radical line of the two shapes' inscribed
# circles (for touching circles, the line through their point of contact).
FOOTPRINT_CELL = 0.003  # metres: the footprint's grid (finest)
FOOTPRINT_LEVELS = (0.005, 0.0075, 0.01, 0.015, 0.02, 0.03)  # neck half-widths tried, metres
MIN_HALF_WIDTH = 0.012  # metres: a part narrower than 2.4 cm is no object of its own
RIM_RADIUS = 0.02  # metres: a container's hollow holds a disc this wide, seen from above
NECK_RATIO = 0.6  # a neck narrower than this share of both sides' widths joins two objects
#                   (touching circles: the grid and the sensor fill the cusp between them)


def split_footprints(
    points: np.ndarray, clusters: list[np.ndarray], table_frame: np.ndarray, min_points: int
) -> list[np.ndarray]:
    """Each cluster (rows of (N, 3) points standing on the table, `table_frame` 4x4 with z
    up; all the scan's points in the sensor's frame), or its parts where its footprint is
    pinched (above), each of `min_points` or more.

    A neck is narrow only where the space beside it is seen to be empty: a box stacked on
    another hides the middle of the lower box's top, a box in front of another hides part
    of its top, and neither footprint may then look like a U. So the cells some cluster
    covers, and at the cluster's top height the cells the sensor cannot see, count as
    footprint too."""
    from scipy import ndimage

    if not clusters:
        return []
    xys = [in_frame(np.take(points, rows, axis=0), table_frame) for rows in clusters]
    size = _spacing(np.concatenate(xys))
    lo = np.min([column_min(xy) for xy in xys], axis=0) - size
    cells = [np.floor((xy - lo) / size).astype(np.int64) + 1 for xy in xys]
    covered = np.zeros(np.max([column_max(c) for c in cells], axis=0) + 3, bool)
    for c in cells:
        covered[c[:, 0], c[:, 1]] = True
    covered = ndimage.binary_fill_holes(ndimage.binary_closing(covered))  # enclosed: unseen
    sight = None
    out = []
    for rows, cell in zip(clusters, cells):
        first, last = column_min(cell) - 1, column_max(cell) + 2
        window = covered[first[0] : last[0], first[1] : last[1]]
        part = _footprint_parts(cell - first, window, size)
        if part.max() > 0 and _rim(cell - first, window.shape, size):
            part[:] = 0
        if part.max() > 0:  # pinched where the clusters leave off: and where it is seen?
            sight = sight or _Sight(points)
            top = np.percentile(in_frame(np.take(points, rows, axis=0), table_frame, 3)[:, 2], 90)
            ij = np.indices(window.shape).reshape(2, -1).T + first - 0.5
            xy = lo + ij * size
            at = table_frame[:3, 3] + xy @ table_frame[:3, :2].T + top * table_frame[:3, 2]
            hidden = sight.hidden(at).reshape(window.shape)
            part = _footprint_parts(cell - first, window | hidden, size)
        sizes = np.bincount(part)
        if len(sizes) < 2 or sizes.min() < min_points:
            out.append(rows)
        else:
            out += [rows[part == k] for k in range(len(sizes))]
    return out


def _spacing(xy: np.ndarray) -> float:
    """The footprint grid's cell: FOOTPRINT_CELL, or the points' median spacing when they
    are sparser (a laser scan on a 1 cm grid), so that sampling leaves no false necks."""
    sample = xy[np.linspace(0, len(xy) - 1, min(len(xy), 2048)).astype(np.int64)]
    spacing = np.median(cKDTree(sample).query(sample, k=2)[0][:, 1]) if len(sample) > 1 else 0
    return max(FOOTPRINT_CELL, float(spacing))


def _rim(cell: np.ndarray, shape: tuple[int, int], size: float) -> bool:
    """Whether the footprint (its (P, 2) grid cells) is a container's rim: inside its convex
    hull it leaves room for a disc of RIM_RADIUS that no point covers (a bowl's hollow, its
    rim lost where the sensor sees it edge-on). Touching tins leave only the cusps between
    them, where no disc of over a quarter of their radius fits."""
    from scipy import ndimage

    inside = np.zeros(shape, bool)
    inside[cell[:, 0], cell[:, 1]] = True
    hollow = hull_cells(inside) & ~ndimage.binary_closing(inside)
    return ndimage.distance_transform_edt(hollow).max() * size >= RIM_RADIUS


SIGHT_BIN = 0.003  # the sensor's view in bins of ~3 mrad (2 Kinect pixels)
SIGHT_MARGIN = 0.01  # metres: a point this much behind what the sensor saw is hidden


class _Sight:
    """What the sensor (at the origin) saw nearest in each direction of its view."""

    def __init__(self, points: np.ndarray):
        points = np.compress(finite_rows(points), points, axis=0)
        keys = self._keys(points)
        # each bin's nearest distance from the points sorted by bin
        order, first = key_runs(keys)
        self.keys = keys[order[first]]
        self.nearest = (
            np.minimum.reduceat(row_norms(points)[order], first) if len(first) else np.zeros(0)
        )

    @staticmethod
    def _keys(points: np.ndarray) -> np.ndarray:
        """Direction bins on a cube around the sensor (any sensor: a camera or a laser):
        the axis a direction is nearest, and the other two coordinates over that one."""
        x, y, z = points[:, 0], points[:, 1], points[:, 2]
        ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
        # np.argmax(|points|, axis=1), the first of equal ones, column by column (5x faster)
        axis = np.where((ax >= ay) & (ax >= az), 0, np.where(ay >= az, 1, 2))
        major = np.where(axis == 0, x, np.where(axis == 1, y, z))
        scale = np.where(major != 0, np.abs(major), 1.0)
        u = np.where(axis == 0, y, np.where(axis == 1, z, x)) / scale  # the next axis
        v = np.where(axis == 0, z, np.where(axis == 1, x, y)) / scale  # and the one after
        face = 2 * axis + (major < 0)
        return (face * 4096 + np.floor(u / SIGHT_BIN).astype(np.int64)) * 4096 + np.floor(
            v / SIGHT_BIN
        ).astype(np.int64)

    def hidden(self, points: np.ndarray) -> np.ndarray:
        """(N,) bool: the sensor saw something nearer than each point, or nothing at all
        in its direction (a hole in the scan: the point may be anywhere)."""
        if len(self.keys) == 0:
            return np.ones(len(points), bool)
        distance = row_norms(points)
        keys = self._keys(points)
        k = np.clip(np.searchsorted(self.keys, keys), 0, len(self.keys) - 1)
        seen = self.keys[k] == keys
        return ~seen | (self.nearest[k] < distance - SIGHT_MARGIN)


def _footprint_parts(cell: np.ndarray, covered: np.ndarray, size: float) -> np.ndarray:
    """(P,) int64: the part of each footprint point (its (P, 2) grid cell), 0 for all when
    the footprint is not pinched; `covered`: the grid's cells some cluster covers (the
    footprint's among them)."""
    from scipy import ndimage

    inside = np.zeros(covered.shape, bool)
    inside[cell[:, 0], cell[:, 1]] = True
    region = ndimage.binary_fill_holes(ndimage.binary_closing(inside)) | covered
    # (padded: beyond the window counts as uncovered)
    depth = ndimage.distance_transform_edt(np.pad(region, 1))[1:-1, 1:-1] * size
    deepest = depth.max()
    for level in (lv for lv in FOOTPRINT_LEVELS if lv <= NECK_RATIO * deepest):
        labels, n = ndimage.label(depth > level)
        if n < 2:
            continue
        peaks = ndimage.maximum(depth, labels, np.arange(1, n + 1))
        mine = np.bincount(labels[cell[:, 0], cell[:, 1]], minlength=n + 1)[1:] > 0
        deep = np.flatnonzero(mine & (peaks * NECK_RATIO >= level) & (peaks >= MIN_HALF_WIDTH))
        if len(deep) < 2:
            continue
        # Each deep part's inscribed circle: its deepest cell and its depth there.
        centres = np.array(ndimage.maximum_position(depth, labels, deep + 1), float)
        radii = peaks[deep] / size
        d2 = ((cell[:, None, :] - centres[None]) ** 2).sum(axis=2) - radii[None] ** 2
        return np.argmin(d2, axis=1)
    return np.zeros(len(cell), np.int64)
