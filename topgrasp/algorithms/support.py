"""Which plane is the table, and which clusters stand on it.

The largest plane in view is not always the table. A floor shows around a table; in clutter
a book, a tray or a board lying on the table can hold more points than the table itself;
furniture beyond the table's edge has level tops of its own; and a blob of points with no
plane at all still has a "largest plane", a slab through it. So the table is chosen among
the planes level with the largest one (`level_planes`), as the one that:

1. is a surface (`behind_share`): nothing is seen just behind it. A table hides its
   underside, and beyond its edge the floor lies far below; a slab through a blob has points
   on both sides, and a book's top has the table a few centimetres behind it;
2. holds enough of the scan (the table stage's `min_fraction`);
3. is no floor (`floors`): no other such plane lies FLOOR_GAP or more above it;
4. has the most points standing on it (`standing_points`): points a tabletop object's
   height above it, over its extent, in columns of the plane's grid that no taller thing
   (a wall, a cabinet) reaches into. Everything on a book also stands on the table beneath
   it, so the table wins; a cabinet's top beside the table holds nothing.

A cluster above the table is an object only when it stands on the table
(`standing_objects`): its base lies inside the table's extent (PCL's tabletop pipeline keeps
the prism above the table's hull), and it touches the table, or is part of an object that
does, or rests on a support hidden beneath it; a robot's arm hanging over the table from
the image border touches nothing, and the table is seen beneath it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topgrasp.algorithms.columns import column_max, column_min, in_frame
from topgrasp.algorithms.planes import PlaneFit, least_squares
from topgrasp.algorithms.sorting import key_runs, stable_argsort

LEVEL_DEG = 10.0  # planes this close to parallel are level with each other
BEHIND = 5.0  # "just behind" a plane: from its inlier distance to this many times it
BEHIND_SHARE = 0.25  # a surface has at most this share of its inliers just behind it
OBJECT_HEIGHTS = (0.01, 0.5)  # metres: what rises this high above a table is a tabletop object
FLOOR_GAP = 0.3  # metres: a table's top stands at least this high above the floor
COLUMN = 0.02  # metres: the grid of columns over a plane (a tabletop object's smallest size)
TABLE_CELL = 0.02  # metres: a table's parts this close (a cell apart) are one surface
HULL_SAMPLE = 4096  # inliers the extent's convex hull is computed from
FLOAT_CELL = 0.005  # metres: the grid the table is looked for beneath a cluster on
FLOAT_GAP = 0.02  # metres: an object's underside this close to the table touches it
# A cluster floats when the table is seen beneath this share of it. Under a round object
# resting on the table (a can on its side) or one whose foot another hides, the sensor sees
# the table only where it overhangs on the sensor's side: at most about half of it.
FLOAT_SHARE = 0.7
INSIDE_SHARE = 0.5  # an object has at least this share of its base inside the table's extent
PART_SHARE = 0.8  # a loose cluster this much within an object's footprint is part of it
LEVEL = 0.01  # metres: a part is no higher than its object's top (plus this)


@dataclass(frozen=True, eq=False)
class Extent:
    """A plane's extent: the convex hull of its inliers, in its frame's x, y (shapely)."""

    frame: np.ndarray
    hull: object

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(N,) bool: which (N, 3) points lie over the extent (projected along the normal)."""
        import shapely

        xy = in_frame(points, self.frame)
        return shapely.contains_xy(self.hull, xy[:, 0], xy[:, 1])


def heights(points: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """(N,) signed distances above the plane, without BLAS (whose threads slow small
    products on a busy machine)."""
    return points[:, 0] * normal[0] + points[:, 1] * normal[1] + points[:, 2] * normal[2] + offset


def level_planes(
    points: np.ndarray, first: PlaneFit, threshold: float, min_points: int, most: int
) -> list[PlaneFit]:
    """Up to `most` planes level with `first` (the largest plane), the largest first, each
    holding at least `min_points` points: the levels where the heights above `first` pile up
    (on bins of a quarter of `threshold`, so that a board lying on a table, a centimetre
    above it, is a level of its own and not half of one plane with the table), each the
    least-squares plane of the points near it (within LEVEL_DEG of `first`), with inliers no
    farther than half-way to the next level (levels that come out the same plane are one)."""
    from scipy import ndimage

    h = heights(points, first.normal, first.offset)
    finite = h[np.isfinite(h)]
    if most < 2 or len(finite) == 0:
        return [first]
    step = threshold / 4
    edges = np.arange(finite.min() - 2 * step, finite.max() + 3 * step, step)
    counts = np.histogram(finite, edges)[0].astype(float)
    smooth = ndimage.convolve1d(counts, [0.25, 0.5, 0.25], mode="constant")
    mass = ndimage.convolve1d(counts, np.ones(9), mode="constant")  # within a threshold
    peak = np.flatnonzero(
        (smooth >= np.r_[0, smooth[:-1]]) & (smooth > np.r_[smooth[1:], 0]) & (mass >= min_points)
    )
    levels: list[int] = []
    for k in peak:  # neighbouring maxima with no clear valley between them are one level
        if levels and smooth[levels[-1] : k + 1].min() >= 0.5 * min(smooth[levels[-1]], smooth[k]):
            levels[-1] = max(levels[-1], k, key=lambda b: smooth[b])
        else:
            levels.append(int(k))
    levels = sorted(levels, key=lambda b: -mass[b])[:most]
    centres = (edges[levels] + edges[np.add(levels, 1)]) / 2
    out = []
    for k, c in enumerate(centres):
        others = np.abs(np.delete(centres, k) - c)
        band = min(threshold, others.min() / 2) if len(others) else threshold
        near = np.flatnonzero(np.abs(h - c) <= band)
        normal, offset = least_squares(np.take(points, near, axis=0), first.normal)
        if normal @ first.normal < np.cos(np.radians(LEVEL_DEG)) or any(
            abs(offset - p.offset) <= band for p in out
        ):
            continue
        inliers = np.flatnonzero(np.abs(heights(points, normal, offset)) <= band)
        if len(inliers) >= min_points:
            out.append(PlaneFit(normal, offset, inliers))
    return out or [first]


def connected(inliers: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """The inliers (rows of (N, 2) `xy`, the points in the plane's frame) of the plane's
    largest connected part: on a grid of TABLE_CELL, cells touching at an edge or a corner.
    A table is one surface; another as high beyond a gap (a cabinet's top past the table's
    edge) is not the table."""
    from scipy import ndimage

    xy = np.take(xy, inliers, axis=0)
    lo = column_min(xy)
    i, j = (np.floor((xy[:, k] - lo[k]) / TABLE_CELL).astype(np.intp) for k in range(2))
    shape = (i.max() + 1, j.max() + 1)
    cell = i * shape[1] + j  # flat: numpy indexes a grid by two index arrays 6x slower
    grid = np.zeros(shape[0] * shape[1], bool)
    grid[cell] = True
    labels, n = ndimage.label(grid.reshape(shape), structure=np.ones((3, 3)))
    if n < 2:
        return inliers
    of = labels.ravel()[cell]
    return inliers[of == np.argmax(np.bincount(of)[1:]) + 1]


def floors(planes: list[PlaneFit]) -> list[bool]:
    """Which of the level planes lie FLOOR_GAP or more below another (a floor under a table;
    the table's offset is the smaller, its normal pointing towards the sensor)."""
    return [any(p.offset - q.offset >= FLOOR_GAP for q in planes) for p in planes]


def behind_share(points: np.ndarray, plane: PlaneFit, threshold: float) -> float:
    """Points just behind the plane (on the side away from the sensor, from beyond its own
    noise, `threshold` or 3 robust sigmas of its inliers, to BEHIND x `threshold`) per
    inlier."""
    h = heights(points, plane.normal, plane.offset)
    own = max(threshold, NOISE_SIGMAS * table_noise(h, plane.inliers))
    behind = np.count_nonzero((h < -own) & (h >= -BEHIND * threshold))
    return behind / max(len(plane.inliers), 1)


def extent(points: np.ndarray, inliers: np.ndarray, frame: np.ndarray) -> Extent:
    """The convex hull of a plane's inliers (rows of (N, 3) points; at most HULL_SAMPLE of
    them, evenly spread) in the plane's `frame` (4, 4)."""
    import shapely
    from scipy.spatial import ConvexHull, QhullError

    rows = inliers[
        np.linspace(0, len(inliers) - 1, min(len(inliers), HULL_SAMPLE)).astype(np.int64)
    ]
    xy = in_frame(np.take(points, rows, axis=0), frame)
    try:
        hull = shapely.Polygon(xy[ConvexHull(xy).vertices])
    except (QhullError, ValueError):  # all inliers on a line: no extent
        hull = shapely.Polygon()
    return Extent(frame, hull)


def standing_points(points: np.ndarray, plane: PlaneFit, where: Extent) -> int:
    """How many points stand on the plane: OBJECT_HEIGHTS above it, over its extent, in a
    COLUMN-wide column of its grid that nothing above OBJECT_HEIGHTS reaches into."""
    low, high = OBJECT_HEIGHTS
    h = heights(points, plane.normal, plane.offset)
    above = np.flatnonzero(h > low)
    if len(above) == 0:
        return 0
    xy = in_frame(np.take(points, above, axis=0), where.frame)
    cells = np.floor(xy / COLUMN).astype(np.int64)
    key = cells[:, 0] * 1_000_003 + cells[:, 1]
    tall = np.isin(key, np.unique(key[h[above] > high]))
    object_like = np.flatnonzero(~tall & (h[above] <= high))
    return int(np.count_nonzero(where.contains(np.take(points, above[object_like], axis=0))))


def standing_objects(
    points: np.ndarray,
    clusters: list[np.ndarray],
    table_heights: np.ndarray,
    table_xy: np.ndarray,
    where: Extent,
    tolerance: float,
) -> tuple[list[np.ndarray], list[tuple[np.ndarray, str]]]:
    """The clusters (rows of (N, 3) points) that stand on the table, and the others with
    the reason.

    table_heights : (N,) every point's height above the table; table_xy : its inliers in
    the frame of `where` (x, y);
    where : its extent; tolerance : the clusters' largest gap.

    A cluster whose base is not over the table's extent is beyond its edge. One with a point
    within FLOAT_GAP of the table stands on it. One without is part of the object it lies
    against (the near wall of a bowl seen from the side, its rim lost to the sensor: within
    that object's footprint, no higher than its top); or, when the table is seen beneath
    FLOAT_SHARE of it, floating (a robot's arm); or else an object whose foot is hidden
    (a can lying on its side, a box behind another).
    """
    import shapely

    objects, excluded, loose = [], [], []
    for rows in clusters:
        h = table_heights[rows]
        base = rows[h <= np.percentile(h, 20)]
        inside = float(np.mean(where.contains(np.take(points, base, axis=0))))
        if inside < INSIDE_SHARE:
            excluded.append(
                (rows, f"beyond the table's edge ({inside:.0%} of its base over the table)")
            )
        elif h.min() <= FLOAT_GAP:
            objects.append(rows)
        else:
            loose.append(rows)
    if not loose:
        return objects, excluded
    frame = where.frame
    loose_xy = [in_frame(np.take(points, rows, axis=0), frame) for rows in loose]
    cells = table_cells(table_xy, bounds(*loose_xy))
    flat = [in_frame(np.take(points, o, axis=0), frame) for o in objects]
    boxes = np.array([[*column_min(xy), *column_max(xy)] for xy in flat]).reshape(-1, 4)
    for rows, xy in zip(loose, loose_xy):
        top = np.percentile(table_heights[rows], 98)
        near = np.flatnonzero(
            (boxes[:, :2] <= xy.max(axis=0) + tolerance).all(axis=1)
            & (boxes[:, 2:] >= xy.min(axis=0) - tolerance).all(axis=1)
        )
        host = next(
            (
                k
                for k in near
                if top <= np.percentile(table_heights[objects[k]], 98) + LEVEL
                and np.mean(
                    shapely.contains_xy(
                        convex_hull(flat[k]).buffer(tolerance),
                        xy[:, 0],
                        xy[:, 1],
                    )
                )
                >= PART_SHARE
            ),
            None,
        )
        if host is not None:
            objects[host] = np.sort(np.concatenate([objects[host], rows]))
            flat[host] = np.r_[flat[host], xy]
            continue
        seen = seen_beneath(xy, table_heights[rows], cells)
        if seen >= FLOAT_SHARE:
            excluded.append(
                (
                    rows,
                    f"floats above the table (the table is seen beneath "
                    f"{seen:.0%} of it; its lowest point is "
                    f"{table_heights[rows].min() * 100:.0f} cm above the table)",
                )
            )
        else:
            objects.append(rows)
    return objects, excluded


@dataclass(frozen=True, eq=False)
class TableCells:
    """Where the table is seen, for `seen_beneath`: `seen[i, j]` for the FLOAT_CELL cell
    (origin + (i, j)) of the table's frame."""

    origin: np.ndarray
    seen: np.ndarray


def table_cells(xy: np.ndarray, within: np.ndarray) -> TableCells:
    """The FLOAT_CELL grid cells where the table's points, (T, 2) `xy` in its frame, are
    seen, in the box `within` (xmin, ymin, xmax, ymax in that frame)."""
    x, y = xy[:, 0], xy[:, 1]
    inside = np.flatnonzero(
        (x >= within[0]) & (y >= within[1]) & (x <= within[2]) & (y <= within[3])
    )
    origin = np.floor(np.asarray(within[:2]) / FLOAT_CELL).astype(np.int64)
    shape = np.floor(np.asarray(within[2:]) / FLOAT_CELL).astype(np.int64) - origin + 1
    i, j = (
        np.floor(np.take(c, inside) / FLOAT_CELL).astype(np.int64) - o
        for c, o in zip((x, y), origin)
    )
    return TableCells(origin, grid_of(i * shape[1] + j, shape))


def bounds(*xys: np.ndarray) -> np.ndarray:
    """(4,) xmin, ymin, xmax, ymax of (P, 2) point sets."""
    return np.r_[
        np.min([column_min(xy) for xy in xys], axis=0),
        np.max([column_max(xy) for xy in xys], axis=0),
    ]


def seen_beneath(xy: np.ndarray, h: np.ndarray, cells: TableCells) -> float:
    """The share of a cluster's footprint cells (FLOAT_CELL) in which the table is seen
    (`cells`, from `table_cells`) although the cluster's lowest point there is more than
    FLOAT_GAP above the table: xy (P, 2), h (P,) its points in the table's frame."""
    cell = np.floor(xy / FLOAT_CELL).astype(np.int64) - cells.origin
    order, starts = key_runs(cell[:, 0] * 1_000_003 + cell[:, 1])
    lowest = np.minimum.reduceat(np.take(h, order), starts)
    at = np.take(cell, order[starts], axis=0)
    grid = ((at >= 0) & (at < cells.seen.shape)).all(axis=1)
    seen = np.zeros(len(starts), bool)
    seen[grid] = cells.seen[at[grid, 0], at[grid, 1]]
    return float(np.mean(seen & (lowest > FLOAT_GAP)))


NOISE_SIGMAS = 3.0  # points this many of the table's noise sigmas above it are above it
NOISE_SAMPLE = 20000  # points the noise is measured on (evenly spread over the table's)


def table_noise(table_heights: np.ndarray, table_rows: np.ndarray) -> float:
    """The sigma of the table's points about its plane, robustly (1.4826 x their median
    absolute deviation, on NOISE_SAMPLE of them): the sensor's noise there."""
    h = table_heights[table_rows[:: max(1, len(table_rows) // NOISE_SAMPLE)]]
    return float(1.4826 * np.median(np.abs(h - np.median(h)))) if len(h) else 0.0


def grow_down(
    points: np.ndarray,
    objects: list[np.ndarray],
    table_heights: np.ndarray,
    low: float,
    high: float,
    radius: float,
) -> list[np.ndarray]:
    """Each object (rows of (N, 3) points) with the points between `low` and `high` above
    the table that lie within `radius` of it, each to its nearest object: an object's foot,
    and the whole of a clamp or a marker a centimetre or two tall, lie below the height
    clusters start at, and are the object's, not the table's."""
    from scipy.spatial import cKDTree

    band = np.flatnonzero((table_heights > low) & (table_heights <= high))
    if len(band) == 0 or not objects:
        return objects
    owner = np.concatenate([np.full(len(o), k) for k, o in enumerate(objects)])
    rows = np.concatenate(objects)
    foot = table_heights[rows] <= high + radius  # only an object's lowest points can be near
    if not foot.any():
        return objects
    distance, nearest = cKDTree(np.take(points, rows[foot], axis=0)).query(
        np.take(points, band, axis=0), distance_upper_bound=radius
    )
    near = np.isfinite(distance)
    gained = owner[foot][nearest[near]]
    return [np.sort(np.concatenate([o, band[near][gained == k]])) for k, o in enumerate(objects)]


def convex_hull(xy: np.ndarray):
    """The convex hull (a shapely geometry) of (P, 2) points. GEOS takes the hull of a
    geometry's coordinates whatever its type, and a LineString through the points takes a
    fifth of the time of a MultiPoint (one Point geometry per point): 0.26 ms, not 1.4, for
    3,000 points; the same hull."""
    import shapely

    return shapely.convex_hull(shapely.linestrings(xy) if len(xy) > 1 else shapely.multipoints(xy))


def hull_cells(mask: np.ndarray) -> np.ndarray:
    """A 2-D grid's cells (bool, `mask`'s shape) inside the convex hull of `mask`'s True
    cells (boundary excluded); none when they lie on a line (or are fewer than three)."""
    import shapely

    rows = np.flatnonzero(mask.any(axis=1))
    first = mask[rows].argmax(axis=1)
    last = mask.shape[1] - 1 - mask[rows, ::-1].argmax(axis=1)
    # the hull of each row's first and last cells is the hull of all (GEOS's: Qhull's
    # set-up alone takes longer on these grids)
    hull = convex_hull(np.r_[np.c_[rows, first], np.c_[rows, last]])
    if shapely.get_type_id(hull) != shapely.GeometryType.POLYGON:  # a line, a point
        return np.zeros(mask.shape, bool)
    i, j = np.indices(mask.shape)
    return shapely.contains_xy(hull, i, j)


def grid_of(cells: np.ndarray, shape) -> np.ndarray:
    """A bool grid of `shape`, True at the flat indices `cells` (numpy indexes a grid by two
    index arrays 6x slower than by one)."""
    grid = np.zeros(shape[0] * shape[1], bool)
    grid[cells] = True
    return grid.reshape(shape)


FLOOR_CELL = 0.005  # metres: the grid an object's footprint is drawn on to find its inside
FLOOR_RISE = 0.001  # metres: a container's floor stands at least this far above the table
FLOOR_POINTS = 10  # a part of a floor holds at least this many points


def container_floors(
    points: np.ndarray,
    objects: list[np.ndarray],
    table_heights: np.ndarray,
    table_rows: np.ndarray,
    table_xy: np.ndarray,
    frame: np.ndarray,
) -> list[np.ndarray]:
    """Each object (rows of (N, 3) points) with the table's points (`table_rows`, and
    `table_xy` in the table's `frame`) that lie inside it: a bowl's or a tray's floor, a few
    millimetres above the table, is within the table's inlier distance, and is the
    container's.

    Inside: in the convex hull of the object's top-down footprint (cells of FLOOR_CELL in the
    table's `frame`), off the footprint. The table beneath an object is hidden, so what is
    seen there is the object's floor, or the table: through a hole (a roll of tape), in a bay
    (inside a banana's curve, between a mug and its handle), under a bowl's curved foot. Each
    connected part of what is seen inside is the floor when it stands above the table around
    the object (their median heights differ by more than FLOOR_RISE and three standard
    errors), in its cells that stand nearer the floor's height than the table's; the table
    does not.
    A point inside two objects (a cup standing in a tray) is the smaller one's."""
    from scipy import ndimage

    if not objects or len(table_rows) == 0:
        return objects
    # Each object's footprint cells, and its box of them with a margin of two cells.
    cells = [
        np.floor(in_frame(np.take(points, rows, axis=0), frame) / FLOOR_CELL).astype(np.int64)
        for rows in objects
    ]
    lows = [column_min(cell) - 2 for cell in cells]
    shapes = [column_max(cell) + 3 - lo for cell, lo in zip(cells, lows)]
    # The table's points in the objects' boxes, in cells of the same grid, sorted by x: each
    # object takes its box's slice.
    first, last = np.min(lows, axis=0), np.max([lo + n for lo, n in zip(lows, shapes)], axis=0)
    cx, cy = (np.floor(table_xy[:, a] / FLOOR_CELL).astype(np.int64) for a in range(2))
    boxed = np.flatnonzero((cx >= first[0]) & (cx < last[0]) & (cy >= first[1]) & (cy < last[1]))
    by_x = boxed[stable_argsort(cx[boxed])]
    table_rows, table_i, table_j = (np.take(a, by_x) for a in (table_rows, cx, cy))
    free = np.ones(len(table_rows), bool)
    out = list(objects)
    for k in sorted(range(len(objects)), key=lambda k: len(objects[k])):
        cell, lo, shape = cells[k] - lows[k], lows[k], shapes[k]
        footprint = grid_of(cell[:, 0] * shape[1] + cell[:, 1], shape)
        wall = ndimage.binary_closing(footprint)  # the sensor's dropouts are no openings
        inside = hull_cells(wall) & ~wall
        a, b = np.searchsorted(table_i, [lo[0], lo[0] + shape[0]])
        column = table_j[a:b] - lo[1]
        near = a + np.flatnonzero((column >= 0) & (column < shape[1]))
        t = (table_i[near] - lo[0]) * shape[1] + (table_j[near] - lo[1])  # their flat cells
        # Parts of what is seen: a floor and the table under a bowl's curved foot (seen from
        # the side) lie on either side of cells hidden by the wall.
        parts, n = ndimage.label(inside & grid_of(t, shape))
        if n == 0:
            continue
        part = parts.ravel()[t]
        around = table_heights[table_rows[near[~ndimage.binary_dilation(wall | inside).ravel()[t]]]]
        if len(around) == 0:
            continue
        big = np.flatnonzero(np.bincount(part, minlength=n + 1) >= FLOOR_POINTS)
        for j in big[big > 0]:
            floor = near[(part == j) & free[near]]
            h = table_heights[table_rows[floor]]
            error = 1.2533 * np.hypot(
                np.std(h) / np.sqrt(len(h)), np.std(around) / np.sqrt(len(around))
            )
            rise = np.median(h) - np.median(around)
            if rise > max(FLOOR_RISE, 3 * error):
                # Of the part, the cells nearer the floor's height than the table's: where
                # a floor and the table's hidden edge meet in one part, the floor.
                key = np.unique(t[np.searchsorted(near, floor)], return_inverse=True)[1]
                level = np.bincount(key, h) / np.bincount(key)
                floor = floor[level[key] > np.median(around) + rise / 2]
                out[k] = np.sort(np.concatenate([out[k], table_rows[floor]]))
                free[floor] = False
    return out
