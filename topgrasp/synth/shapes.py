"""Triangle meshes of the objects, the table and the floor of synthetic table-top scenes.

Frames:
- OBJECT frame: z up, the object's base on the plane z = 0, origin at the object's reference
  point (the axis of a round object, the centre of the bounding box otherwise), metres.
- WORLD frame: z up, table top at z = 0, metres. A Shape stands at world (x, y) turned by
  `yaw` (radians, about z) on a surface at height `base` (0: the table; another shape's top
  when stacked, `Shape.on`), optionally tilted by `roll` and `pitch` first (about the
  object's x and y axes, `Shape.tilted`), resting with its lowest point on that surface:
  p_world = Rz(yaw) Ry(pitch) Rx(roll) p_object + (x, y, lift).

Meshes are closed and outward-oriented where that makes sense (all objects and the table; the
floor is a single quad), built from meshes.py's lathes, prisms and tubes. The renderer lives
in render.py.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from topgrasp.synth.meshes import (
    SEGMENTS,
    block,
    block_parts,
    circle,
    lathe,
    lathe_parts,
    merged,
    prism,
    prism_parts,
    projected_union,
    tube,
    tube_parts,
)

# Plausible RGB colours per kind of thing (uint8 values).
COLORS = {
    "can": (200, 20, 30),
    "cylinder": (70, 120, 190),
    "box": (200, 150, 90),
    "cube": (181, 137, 84),
    "bowl": (235, 235, 225),
    "mug": (60, 160, 110),
    "banana": (230, 200, 50),
    "lshape": (150, 90, 170),
    "table": (150, 110, 75),
    "floor": (90, 90, 95),
}


@dataclass(frozen=True, eq=False)
class Shape:
    """A triangle mesh standing on the table, with what is known of its top surface.

    vertices  : (V, 3) float64, object frame, metres
    triangles : (T, 3) int64, counter-clockwise seen from outside
    x, y, yaw : where it stands, world frame (metres, radians)
    color     : (r, g, b) uint8 values
    top_height: metres above the table of the top surface (the highest point for a shape
                whose top is not flat, e.g. the banana)
    top_outline: (exterior (P, 2), holes tuple of (Q, 2)), object frame x, y, or None when
                 the top is not a flat face known analytically
    top_circle : (outer radius, inner radius or 0.0) when the top outline is a disc or an
                 annulus centred on the object frame's origin, else None
    params    : the constructor's arguments (JSON-able)
    footprint_local : (P, 2) object-frame outline of the vertical projection when the
                constructor knows it (round shapes); else computed from the mesh
    parts     : the solid as convex pieces for a physics engine (which collides a mesh as
                its convex hull): each (k, 3) float64 object-frame points, metres, whose
                hull is one piece; the hulls' union is the solid to within
                meshes.PARTS_TOL (built by meshes.py's *_parts beside the mesh; () for
                the floor, a single quad)
    """

    type: str
    name: str
    params: dict[str, Any]
    vertices: np.ndarray
    triangles: np.ndarray
    color: tuple[int, int, int]
    top_height: float
    top_outline: tuple[np.ndarray, tuple[np.ndarray, ...]] | None = None
    top_circle: tuple[float, float] | None = None
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    footprint_local: np.ndarray | None = None
    base: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    graspable: bool = True  # False: no two-finger top grasp can take it (a book, a tray)
    print: str | None = None  # a pattern printed on it in `print_color` (PRINTS)
    print_color: tuple[int, int, int] = (255, 255, 255)
    parts: tuple[np.ndarray, ...] = ()

    def at(self, x: float, y: float, yaw: float = 0.0) -> Shape:
        """The same shape standing at world (x, y) with `yaw` (radians)."""
        return replace(self, x=float(x), y=float(y), yaw=float(yaw))

    def on(
        self, support: Shape, dx: float = 0.0, dy: float = 0.0, yaw: float | None = None
    ) -> Shape:
        """The same shape standing on `support`'s level top, offset by world (dx, dy) from
        its reference point (stacked boxes, a cup on a book)."""
        if support.tilted_:
            raise ValueError(f"Shape.on: {support.name}'s top is not level")
        return replace(
            self,
            x=support.x + float(dx),
            y=support.y + float(dy),
            yaw=support.yaw if yaw is None else float(yaw),
            base=support.top_z,
        )

    def tilted(self, roll: float = 0.0, pitch: float = 0.0) -> Shape:
        """The same shape turned by `roll` and `pitch` (radians, about its own x and y axes)
        before its yaw, resting on its lowest point (an object leaning on another)."""
        return replace(self, roll=float(roll), pitch=float(pitch))

    @property
    def tilted_(self) -> bool:
        return self.roll != 0.0 or self.pitch != 0.0

    @property
    def top_z(self) -> float:
        """World height of the top (`top_height` above what it stands on; untilted only)."""
        return self.base + self.top_height

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) object -> world rotation."""
        cz, sz = np.cos(self.yaw), np.sin(self.yaw)
        cy, sy = np.cos(self.pitch), np.sin(self.pitch)
        cx, sx = np.cos(self.roll), np.sin(self.roll)
        rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
        ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
        rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
        return rz @ ry @ rx

    @property
    def pose(self) -> np.ndarray:
        """(4, 4) object -> world."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        lift = self.base
        if self.tilted_:  # rest the lowest point where the untilted one would be
            lift += self.vertices[:, 2].min() - (self.vertices @ m[2, :3]).min()
        m[:3, 3] = self.x, self.y, lift
        return m

    def printed(self, pattern: str, color: Iterable[int]) -> Shape:
        """The same shape with `pattern` (one of PRINTS) printed on it in `color`."""
        if pattern not in PRINTS:
            raise ValueError(f"Shape.printed: no pattern {pattern!r}; one of {sorted(PRINTS)}")
        r, g, b = (int(c) for c in color)
        return replace(self, print=pattern, print_color=(r, g, b))

    def printed_at(self, world: np.ndarray) -> np.ndarray:
        """(P,) bool: which (P, 3) world points on the shape's surface carry its print."""
        if self.print is None:
            return np.zeros(len(world), bool)
        m = self.pose
        local = (np.asarray(world, float) - m[:3, 3]) @ m[:3, :3]
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        return PRINTS[self.print](local, lo, hi)

    def world_vertices(self) -> np.ndarray:
        """(V, 3) float64 vertices in the world frame."""
        m = self.pose
        return self.vertices @ m[:3, :3].T + m[:3, 3]

    def to_world_2d(self, xy: np.ndarray) -> np.ndarray:
        """(P, 2) object-frame x, y -> (P, 2) world x, y."""
        m = self.pose
        return np.asarray(xy, float) @ m[:2, :2].T + m[:2, 3]

    def footprint(self):
        """shapely Polygon: the vertical projection of the shape onto the table, world frame."""
        from shapely import Polygon

        if self.footprint_local is not None and not self.tilted_:
            return Polygon(self.to_world_2d(self.footprint_local))
        return projected_union(self.world_vertices(), self.triangles)


# What real boxes and tins carry printed on them, in the object frame (local (P, 3), the
# mesh's bounds lo, hi): a tin's label band, a label round two thirds of it, a logo on each
# face, stripes, a lid. None of them is an object of its own: the colour split must leave
# them whole (algorithms/colours.py).
def _band(local, lo, hi):
    z = (local[:, 2] - lo[2]) / (hi[2] - lo[2])
    return (z > 0.35) & (z < 0.65)


def _label(local, lo, hi):
    centre = (lo + hi) / 2
    angle = np.arctan2(local[:, 1] - centre[1], local[:, 0] - centre[0])
    return np.abs(angle) < np.radians(120.0)


def _logo(local, lo, hi):
    centre, size = (lo + hi) / 2, hi - lo
    r = 0.3 * np.min(size[:2])
    d = local - centre
    # a disc seen from above on the top, and from each side on the side faces
    top = (local[:, 2] > hi[2] - 1e-4) & (d[:, 0] ** 2 + d[:, 1] ** 2 < r**2)
    side_x = (np.abs(d[:, 0]) > size[0] / 2 - 1e-4) & (d[:, 1] ** 2 + d[:, 2] ** 2 < r**2)
    side_y = (np.abs(d[:, 1]) > size[1] / 2 - 1e-4) & (d[:, 0] ** 2 + d[:, 2] ** 2 < r**2)
    return top | side_x | side_y


def _stripes(local, lo, hi):
    width = 0.25 * np.min((hi - lo)[:2])
    return np.floor((local[:, 0] + local[:, 1] + local[:, 2]) / width).astype(np.int64) % 2 == 1


def _lid(local, lo, hi):
    return local[:, 2] > hi[2] - min(0.012, 0.2 * (hi[2] - lo[2]))


PRINTS = {"band": _band, "label": _label, "logo": _logo, "stripes": _stripes, "lid": _lid}


# ---------------------------------------------------------------- objects


def cylinder(
    radius: float = 0.03, height: float = 0.1, *, name: str = "cylinder", color=COLORS["cylinder"]
) -> Shape:
    """A closed upright cylinder; top = disc of `radius` at `height`."""
    profile = [(0.0, 0.0), (radius, 0.0), (radius, height), (0.0, height)]
    v, t = lathe(profile)
    return Shape(
        "cylinder",
        name,
        {"radius": radius, "height": height},
        v,
        t,
        tuple(color),
        float(height),
        (circle(radius), ()),
        (float(radius), 0.0),
        footprint_local=circle(radius, SEGMENTS),
        parts=tuple(lathe_parts(profile)),
    )


def can(
    radius: float = 0.034,
    height: float = 0.123,
    lid_radius: float = 0.0265,
    shoulder: float = 0.013,
    neck: float = 0.003,
    *,
    name: str = "can",
    color=COLORS["can"],
) -> Shape:
    """A drinks can: body of `radius`, a conical shoulder `shoulder` tall narrowing to a
    vertical neck `neck` tall, and a flat lid of `lid_radius` at `height` (the top surface).
    Defaults: a 330 ml coke can (diameter 68 mm, height 123 mm, lid radius 26.5 mm)."""
    body = height - neck - shoulder
    profile = [
        (0.0, 0.0),
        (radius, 0.0),
        (radius, body),
        (lid_radius, body + shoulder),
        (lid_radius, height),
        (0.0, height),
    ]
    v, t = lathe(profile)
    params = {
        "radius": radius,
        "height": height,
        "lid_radius": lid_radius,
        "shoulder": shoulder,
        "neck": neck,
    }
    return Shape(
        "can",
        name,
        params,
        v,
        t,
        tuple(color),
        float(height),
        (circle(lid_radius), ()),
        (float(lid_radius), 0.0),
        footprint_local=circle(radius, SEGMENTS),
        parts=tuple(lathe_parts(profile)),
    )


def box(
    sx: float = 0.1, sy: float = 0.1, sz: float = 0.1, *, name: str = "box", color=COLORS["box"]
) -> Shape:
    """A closed box of sx x sy x sz, centred on the object origin; top = sx x sy rectangle."""
    hx, hy = sx / 2.0, sy / 2.0
    rect = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    v, t = prism(rect, sz)
    return Shape(
        "box",
        name,
        {"sx": sx, "sy": sy, "sz": sz},
        v,
        t,
        tuple(color),
        float(sz),
        (rect, ()),
        parts=tuple(prism_parts(rect, sz)),
    )


def _bowl_outer(s: np.ndarray, radius: float, foot: float) -> np.ndarray:
    """Outer radius of the bowl at relative height s in [0, 1]: a quarter ellipse from the
    foot (horizontal tangent) to the rim (vertical tangent)."""
    return foot + (radius - foot) * np.sqrt(np.clip(1.0 - (1.0 - s) ** 2, 0.0, None))


def bowl(
    radius: float = 0.098,
    height: float = 0.035,
    wall: float = 0.004,
    foot: float = 0.55,
    *,
    name: str = "bowl",
    color=COLORS["bowl"],
) -> Shape:
    """An open bowl: a shell `wall` thick whose outer wall curves from a flat foot
    (`foot` x radius) up to a vertical rim. Its top is the flat rim annulus at `height`,
    outer radius `radius`, inner radius radius - wall; the inside is lower (floor at z=wall)."""
    rf = foot * radius
    s_out = np.linspace(0.0, 1.0, 25)
    s_in = np.linspace(1.0, wall / height, 25)
    outer = np.column_stack([_bowl_outer(s_out, radius, rf), s_out * height])
    inner = np.column_stack([_bowl_outer(s_in, radius, rf) - wall, s_in * height])
    profile = np.vstack([[0.0, 0.0], outer, inner, [0.0, wall]])
    v, t = lathe(profile)
    params = {"radius": radius, "height": height, "wall": wall, "foot": foot}
    return Shape(
        "bowl",
        name,
        params,
        v,
        t,
        tuple(color),
        float(height),
        (circle(radius), (circle(radius - wall)[::-1],)),
        (float(radius), float(radius - wall)),
        footprint_local=circle(radius, SEGMENTS),
        parts=tuple(lathe_parts(profile)),
    )


def mug(
    radius: float = 0.04,
    height: float = 0.095,
    wall: float = 0.004,
    handle: float = 0.03,
    *,
    name: str = "mug",
    color=COLORS["mug"],
) -> Shape:
    """An open cylindrical cup (wall and bottom `wall` thick) with a C-shaped handle
    reaching `handle` metres out from the wall along the object's +x (0: no handle).
    The handle stays below the rim, so the top is the rim annulus at `height`."""
    profile = [
        (0.0, 0.0),
        (radius, 0.0),
        (radius, height),
        (radius - wall, height),
        (radius - wall, wall),
        (0.0, wall),
    ]
    v, t = lathe(profile)
    parts = lathe_parts(profile)
    if handle > 0:
        from shapely import Polygon

        # Half an ellipse in the object's xz plane, both ends buried in the wall.
        tube_r = 0.006
        zc, hz = 0.5 * height, 0.3 * height
        a = np.linspace(-np.pi / 2, np.pi / 2, 33)
        x0 = radius - wall / 2.0
        path = np.column_stack(
            [x0 + (handle + wall / 2.0 - tube_r) * np.cos(a), np.zeros_like(a), zc + hz * np.sin(a)]
        )
        hv, ht = tube(path, np.full(len(a), tube_r), (0.0, 1.0, 0.0), segments=16)
        # its ends overlap the wall (the mesh's do too): the pieces' union is still the mug
        parts += tube_parts(path, np.full(len(a), tube_r), (0.0, 1.0, 0.0), segments=16)
        footprint = projected_union(hv, ht).union(Polygon(circle(radius, SEGMENTS)))
        footprint = np.asarray(footprint.exterior.coords)[:-1]
        t = np.vstack([t, ht + len(v)])
        v = np.vstack([v, hv])
    else:
        footprint = circle(radius, SEGMENTS)
    params = {"radius": radius, "height": height, "wall": wall, "handle": handle}
    return Shape(
        "mug",
        name,
        params,
        v,
        t,
        tuple(color),
        float(height),
        (circle(radius), (circle(radius - wall)[::-1],)),
        (float(radius), float(radius - wall)),
        footprint_local=footprint,
        parts=tuple(parts),
    )


def _banana_mesh(
    chord: float, bulge_y: float, bulge_z: float, radius: float, tip_radius: float, n: int = 49
) -> tuple[np.ndarray, np.ndarray, Callable[[], list[np.ndarray]]]:
    """A tapered tube along a circular arc: chord along x, the tips bulging by
    (bulge_y, bulge_z) relative to the middle (the arc's plane is tilted about the chord):
    vertices, triangles and a function giving its convex pieces (meshes.tube_parts; only
    the last of banana's fits needs them), object frame, metres."""
    sag = float(np.hypot(bulge_y, bulge_z))
    w = np.array([0.0, bulge_y, bulge_z]) / sag  # from the middle towards the tips' side
    rc = (chord**2 / 4.0 + sag**2) / (2.0 * sag)  # arc radius
    half = np.arcsin(chord / (2.0 * rc))
    a = np.linspace(-half, half, n)
    path = np.outer(rc * np.sin(a), [1.0, 0.0, 0.0]) + np.outer(rc * (1.0 - np.cos(a)), w)
    s = np.linspace(0.0, 1.0, n)
    radii = tip_radius + (radius - tip_radius) * np.sin(np.pi * s) ** 0.6
    plane_normal = np.cross([1.0, 0.0, 0.0], w)
    v, t = tube(path, radii, plane_normal, segments=32)
    lo, hi = v.min(axis=0), v.max(axis=0)
    # Stand it on the table, centred on its bounding box in x, y.
    offset = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, lo[2]]

    def parts() -> list[np.ndarray]:
        return [p - offset for p in tube_parts(path, radii, plane_normal, segments=32)]

    return v - offset, t, parts


def banana(
    length: float = 0.175,
    width: float = 0.077,
    height: float = 0.058,
    radius: float = 0.018,
    tip_radius: float = 0.005,
    *,
    name: str = "banana",
    color=COLORS["banana"],
) -> Shape:
    """A curved tapered tube lying on the table whose bounding box is about
    length (x) x width (y) x height (z), metres (defaults: the report's banana).

    It rests on its middle; the tips curve towards +y and up (its arc's plane is tilted
    about the chord). The top is not flat: top_height is the highest point, no outline.
    """
    chord, by, bz = length - 2 * tip_radius, width - radius - tip_radius, height - 2 * radius
    for _ in range(8):  # fixed-point fit of the bounding box (it converges in a few steps)
        v, t, parts = _banana_mesh(chord, by, max(bz, 1e-4), radius, tip_radius)
        ext = v.max(axis=0) - v.min(axis=0)
        chord += length - ext[0]
        by += width - ext[1]
        bz += height - ext[2]
    params = {
        "length": length,
        "width": width,
        "height": height,
        "radius": radius,
        "tip_radius": tip_radius,
    }
    footprint = np.asarray(projected_union(v, t).exterior.coords)[:-1]
    return Shape(
        "banana",
        name,
        params,
        v,
        t,
        tuple(color),
        float(v[:, 2].max()),
        footprint_local=footprint,
        parts=tuple(parts()),
    )


def lshape(
    sx: float = 0.12,
    sy: float = 0.10,
    arm: float = 0.04,
    height: float = 0.05,
    *,
    name: str = "lshape",
    color=COLORS["lshape"],
) -> Shape:
    """An L-shaped block: two arms `arm` wide along the -x and -y sides of an sx x sy
    bounding box centred on the object origin (which lies outside the L when arm < half
    the sides: its top outline is concave), `height` tall; top = the L at `height`."""
    x0, y0, x1, y1 = -sx / 2, -sy / 2, sx / 2, sy / 2
    # Counter-clockwise, starting at the inner (reflex) corner so the cap fan stays inside.
    outline = np.array(
        [[x0 + arm, y0 + arm], [x0 + arm, y1], [x0, y1], [x0, y0], [x1, y0], [x1, y0 + arm]]
    )
    v, t = prism(outline, height)
    params = {"sx": sx, "sy": sy, "arm": arm, "height": height}
    return Shape(
        "lshape",
        name,
        params,
        v,
        t,
        tuple(color),
        float(height),
        (outline, ()),
        parts=tuple(prism_parts(outline, height)),
    )


def book(
    sx: float = 0.24, sy: float = 0.17, sz: float = 0.03, *, name: str = "book", color=(40, 70, 140)
) -> Shape:
    """A book lying flat: a box wider than a gripper opens, so other objects can stand on
    it and no top grasp takes it (graspable False)."""
    return replace(box(sx, sy, sz, name=name, color=color), type="book", graspable=False)


def board(
    sx: float = 0.37,
    sy: float = 0.24,
    sz: float = 0.016,
    *,
    name: str = "board",
    color=(170, 140, 100),
) -> Shape:
    """A board lying flat (a chopping board, a shelf): a thin box wider than a gripper
    opens, for objects to stand on (graspable False)."""
    return replace(box(sx, sy, sz, name=name, color=color), type="board", graspable=False)


def tray(
    sx: float = 0.32,
    sy: float = 0.22,
    height: float = 0.025,
    wall: float = 0.008,
    floor: float = 0.006,
    *,
    name: str = "tray",
    color=(120, 120, 125),
) -> Shape:
    """An open tray: a flat bottom `floor` thick with a rim `height` tall and `wall` thick;
    objects stand on its bottom. Wider than a gripper opens: graspable False."""
    hx, hy = sx / 2.0, sy / 2.0
    blocks = [
        (-hx, -hy, hx, hy, 0.0, floor),
        (-hx, -hy, hx, -hy + wall, floor, height),
        (-hx, hy - wall, hx, hy, floor, height),
        (-hx, -hy + wall, -hx + wall, hy - wall, floor, height),
        (hx - wall, -hy + wall, hx, hy - wall, floor, height),
    ]
    v, t = merged([block(*b) for b in blocks])
    rect = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    inner = np.array(
        [
            [-hx + wall, -hy + wall],
            [-hx + wall, hy - wall],
            [hx - wall, hy - wall],
            [hx - wall, -hy + wall],
        ]
    )
    params = {"sx": sx, "sy": sy, "height": height, "wall": wall, "floor": floor}
    return Shape(
        "tray",
        name,
        params,
        v,
        t,
        tuple(color),
        float(height),
        (rect, (inner,)),
        footprint_local=rect,
        graspable=False,
        parts=tuple(block_parts(*b) for b in blocks),
    )


def tray_floor(shape: Shape) -> float:
    """World height of a tray's bottom, where objects in it stand."""
    return shape.base + shape.params["floor"]


def marker(
    radius: float = 0.008, length: float = 0.13, *, name: str = "marker", color=(30, 30, 30)
) -> Shape:
    """A pen or marker lying on the table along the object's x axis: a capped cylinder
    `2 radius` tall. Its top is a line, not a face: no outline."""
    path = np.column_stack(
        [np.linspace(-length / 2, length / 2, 9), np.zeros(9), np.full(9, radius)]
    )
    v, t = tube(path, np.full(9, radius), (0.0, 0.0, 1.0), segments=24)
    lowest = v[:, 2].min()
    v[:, 2] -= lowest
    parts = tube_parts(path, np.full(9, radius), (0.0, 0.0, 1.0), segments=24)
    return Shape(
        "marker",
        name,
        {"radius": radius, "length": length},
        v,
        t,
        tuple(color),
        float(v[:, 2].max()),
        parts=tuple(p - [0.0, 0.0, lowest] for p in parts),
    )


def scissors(
    length: float = 0.17,
    blade: float = 0.016,
    thickness: float = 0.008,
    angle_deg: float = 14.0,
    *,
    name: str = "scissors",
    color=(200, 60, 60),
) -> Shape:
    """Closed scissors lying flat: two blades `length` long crossing at `angle_deg`, each
    `thickness` thick (the second on the first), handles at -x. Flat top: no outline."""
    meshes, pieces = [], []
    for k, turn in enumerate((np.radians(angle_deg) / 2, -np.radians(angle_deg) / 2)):
        box_ = (-length / 2, -blade / 2, length / 2, blade / 2, k * thickness, (k + 1) * thickness)
        v, t = block(*box_)
        c, s_ = np.cos(turn), np.sin(turn)
        turned = np.array([[c, s_, 0.0], [-s_, c, 0.0], [0.0, 0.0, 1.0]])
        meshes.append((v @ turned, t))
        pieces.append(block_parts(*box_) @ turned)
    v, t = merged(meshes)
    params = {"length": length, "blade": blade, "thickness": thickness, "angle_deg": angle_deg}
    return Shape(
        "scissors", name, params, v, t, tuple(color), float(2 * thickness), parts=tuple(pieces)
    )


def clamp(
    sx: float = 0.11,
    sy: float = 0.07,
    arm: float = 0.022,
    height: float = 0.025,
    *,
    name: str = "clamp",
    color=(230, 120, 20),
) -> Shape:
    """A small clamp lying flat: an L `height` (1 to 3 cm) tall."""
    shape = lshape(sx, sy, arm, height, name=name, color=color)
    return replace(shape, type="clamp")


# ---------------------------------------------------------------- not objects
# Things a sensor sees beside the objects that no tabletop pipeline should grasp. They are
# rendered with the background label 0.


def robot_gripper(reach: float = 0.45, *, name: str = "robot_arm", color=(170, 175, 185)) -> Shape:
    """A robot's forearm, wrist and open parallel gripper, fingertips at the object origin
    pointing down (-z), the forearm reaching `reach` metres along -x at 0.12 m above the
    fingertips. Place it with `base` > 0 (it hangs over the table) near the image border."""
    fingers = [(-0.01, y - 0.005, 0.01, y + 0.005, 0.0, 0.05) for y in (-0.045, 0.035)]
    blocks = fingers + [
        (-0.02, -0.055, 0.02, 0.055, 0.05, 0.08),  # palm
        (-0.04, -0.04, 0.04, 0.04, 0.08, 0.16),  # wrist
        (-reach, -0.045, 0.0, 0.045, 0.12, 0.21),  # forearm
    ]
    v, t = merged([block(*b) for b in blocks])
    return Shape(
        "robot_arm",
        name,
        {"reach": reach},
        v,
        t,
        tuple(color),
        0.21,
        graspable=False,
        parts=tuple(block_parts(*b) for b in blocks),
    )


def cabinet(
    sx: float = 0.5,
    sy: float = 0.4,
    sz: float = 0.8,
    *,
    name: str = "cabinet",
    color=(210, 200, 180),
) -> Shape:
    """Furniture standing on the floor beside the table (a cabinet, a chair): a box."""
    return replace(box(sx, sy, sz, name=name, color=color), type="cabinet", graspable=False)


def rig(
    sx: float = 0.3,
    sy: float = 0.3,
    sz: float = 1.2,
    bar: float = 0.03,
    *,
    name: str = "rig",
    color=(190, 190, 200),
) -> Shape:
    """A metal rig: four vertical bars on the corners of sx x sy, tied by two rings of
    horizontal bars, `sz` tall (a sensor mount, a shelf frame)."""
    hx, hy, b = sx / 2.0, sy / 2.0, bar / 2.0
    bars = [(x - b, y - b, x + b, y + b, 0.0, sz) for x in (-hx, hx) for y in (-hy, hy)]
    for z in (0.4 * sz, 0.95 * sz):
        bars += [
            (-hx, -hy - b, hx, -hy + b, z, z + bar),
            (-hx, hy - b, hx, hy + b, z, z + bar),
            (-hx - b, -hy, -hx + b, hy, z, z + bar),
            (hx - b, -hy, hx + b, hy, z, z + bar),
        ]
    v, t = merged([block(*c) for c in bars])
    return Shape(
        "rig",
        name,
        {"sx": sx, "sy": sy, "sz": sz, "bar": bar},
        v,
        t,
        tuple(color),
        float(sz),
        graspable=False,
        parts=tuple(block_parts(*c) for c in bars),
    )


# ---------------------------------------------------------------- the room


def table(
    sx: float = 1.0, sy: float = 0.8, thickness: float = 0.03, *, color=COLORS["table"]
) -> Shape:
    """The table: a closed slab sx x sy centred on the world origin, top at z = 0."""
    hx, hy = sx / 2.0, sy / 2.0
    rect = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    v, t = prism(rect, thickness, z0=-thickness)
    return Shape(
        "table",
        "table",
        {"sx": sx, "sy": sy, "thickness": thickness},
        v,
        t,
        tuple(color),
        0.0,
        (rect, ()),
        parts=tuple(prism_parts(rect, thickness, z0=-thickness)),
    )


def floor(depth: float = 0.515, size: float = 10.0, *, color=COLORS["floor"]) -> Shape:
    """The floor: one square quad `size` wide, `depth` below the table top (z = -depth)."""
    h = size / 2.0
    v = np.array([[-h, -h, -depth], [h, -h, -depth], [h, h, -depth], [-h, h, -depth]])
    t = np.array([[0, 1, 2], [0, 2, 3]], np.int64)
    return Shape(
        "floor", "floor", {"depth": depth, "size": size}, v, t, tuple(color), -float(depth)
    )


# ---------------------------------------------------------------- from ground truth

#: The constructor of each `type` a ground-truth sidecar names (render.ground_truth).
CONSTRUCTORS: dict[str, Callable[..., Shape]] = {
    "cylinder": cylinder,
    "can": can,
    "box": box,
    "bowl": bowl,
    "mug": mug,
    "banana": banana,
    "lshape": lshape,
    "book": book,
    "board": board,
    "tray": tray,
    "marker": marker,
    "scissors": scissors,
    "clamp": clamp,
    "robot_arm": robot_gripper,
    "cabinet": cabinet,
    "rig": rig,
}


def from_ground_truth(entry: dict) -> Shape:
    """The Shape one element of a ground-truth sidecar's `objects` or `distractors` list
    describes: its `type`'s constructor called with its `params`, `name` and `color` (a
    distractor's, which the sidecar leaves out, is the constructor's), standing where its
    `pose` says (x, y, yaw, base, roll, pitch; world frame, metres, radians), with its
    `graspable` and `print` when given. Its `pose` property is then the sidecar's
    `pose.matrix` (object -> world) to rounding. ValueError for a type with no constructor.
    """
    kind = entry["type"]
    if kind not in CONSTRUCTORS:
        raise ValueError(
            f"from_ground_truth: no constructor for type {kind!r}; one of {sorted(CONSTRUCTORS)}"
        )
    extra: dict[str, Any] = {"name": entry["name"]}
    if entry.get("color") is not None:
        extra["color"] = tuple(int(c) for c in entry["color"])
    shape = CONSTRUCTORS[kind](**entry["params"], **extra)
    pose = entry["pose"]
    x, y, yaw, base, roll, pitch = (
        float(pose[k]) for k in ("x", "y", "yaw", "base", "roll", "pitch")
    )
    shape = replace(shape, x=x, y=y, yaw=yaw, base=base, roll=roll, pitch=pitch)
    if "graspable" in entry:
        shape = replace(shape, graspable=bool(entry["graspable"]))
    if entry.get("print") is not None:
        shape = shape.printed(entry["print"]["pattern"], entry["print"]["color"])
    return shape
