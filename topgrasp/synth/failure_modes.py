"""Scenes of the ways real cluttered scans go wrong, each with ground truth.

Every kind is a function seed -> (Cloud, ground truth) whose layout, sizes and camera are
drawn from the seed, so a rule that only fits one layout does not pass them all:

- flat_support : a book, a tray or a board lying on the table with objects on it (the
  largest plane in view need not be the table);
- table_edge : the table's far edge in view, the floor 0.74 m below it, furniture and a
  metal rig beyond it (things above the table plane that stand on no table);
- robot_arm : a robot's arm and open gripper hanging into the view from the image border;
- touching_cylinders : cans and cylinders of one height standing rim to rim;
- touching_boxes : boxes flush side by side, stacked flush and offset, one leaning on another;
- containers_oblique : bowls and mugs seen 45 to 70 degrees from the vertical;
- low_flat : a clamp, scissors, a marker, flat boxes: 1 to 3 cm tall;
- dense_clutter : 20 to 24 objects of every kind, some touching;
- printed : boxes and tins with a label band, a label round two thirds of them, logos,
  stripes or a lid printed on them in another colour (none of which is an object of its
  own), and two printed boxes flush.

World frame: z up, table top at z = 0, metres (shapes.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from topgrasp.model import Cloud
from topgrasp.synth import shapes as S
from topgrasp.synth.render import BENCH_NOISE, Camera, Room, render_scene

TABLE_HEIGHT = 0.74  # a real table's top above the floor


def _aimed(rng, target, distance=(0.7, 0.9), tilt=(35.0, 50.0)) -> Camera:
    """An oblique camera at a random distance, tilt and azimuth (within 40 degrees of the
    table's -y side, where a robot would stand) looking at `target`."""
    return Camera.oblique(
        rng.uniform(*distance),
        rng.uniform(*tilt),
        azimuth_deg=rng.uniform(-40.0, 40.0),
        target=target,
    )


def _random_object(rng, tall: float = 0.15) -> S.Shape:
    """One object a two-finger gripper can take from above, of a random kind, size and
    colour, at most `tall` metres high."""
    return _paint([_random_shape(rng, tall)], rng)[0]


def _paint(shapes, rng) -> list[S.Shape]:
    """The shapes in random colours (real boxes and tins are rarely all one colour)."""
    return [replace(s, color=tuple(int(c) for c in rng.integers(40, 230, 3))) for s in shapes]


def _random_shape(rng, tall: float) -> S.Shape:
    kind = rng.choice(["can", "cylinder", "box", "box", "mug", "bowl", "banana", "lshape"])
    u = rng.uniform
    if kind == "can":
        return S.can(height=min(tall, 0.123))
    if kind == "cylinder":
        return S.cylinder(u(0.02, 0.04), u(0.04, tall))
    if kind == "box":
        return S.box(u(0.04, 0.12), u(0.03, 0.075), u(0.03, tall))
    if kind == "mug":
        return S.mug(u(0.03, 0.045), u(0.07, min(tall, 0.11)), 0.004, u(0.0, 0.03))
    if kind == "bowl":
        return S.bowl(u(0.05, 0.08), u(0.035, 0.05), 0.004)
    if kind == "banana":
        return S.banana()
    return S.lshape(u(0.09, 0.12), u(0.08, 0.10), 0.035, u(0.03, 0.05))


def _scatter(shapes, rng, region, placed=(), gap: float = 0.03, tries: int = 400) -> list[S.Shape]:
    """`shapes` at random positions and yaws inside `region` (xmin, xmax, ymin, ymax) whose
    footprints stay `gap` apart from each other and from `placed`; a shape that finds no
    room is left out."""
    from shapely import Polygon

    xmin, xmax, ymin, ymax = region
    area = Polygon([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)])
    taken = [p.footprint().buffer(gap / 2) for p in placed]
    out = []
    for shape in shapes:
        for _ in range(tries):
            moved = (
                shape.at(
                    rng.uniform(xmin, xmax), rng.uniform(ymin, ymax), rng.uniform(0, 2 * np.pi)
                )
                if shape.base == 0.0
                else shape
            )
            fp = moved.footprint().buffer(gap / 2)
            if area.contains(fp) and not any(fp.intersects(t) for t in taken):
                out.append(moved)
                taken.append(fp)
                break
    return out


def _centre(shapes) -> tuple[float, float, float]:
    xy = np.array([[s.x, s.y] for s in shapes])
    return (float(xy[:, 0].mean()), float(xy[:, 1].mean()), 0.0)


def flat_support(seed: int = 0) -> tuple[Cloud, dict]:
    """A book, a tray and a board on the table, two objects on each, more around them."""
    rng = np.random.default_rng(seed)
    u = rng.uniform
    # the table in three zones, one support in each, turned a little
    zones = rng.permutation([(-0.27, -0.12), (0.22, -0.1), (0.0, 0.17)])
    made = [
        S.book(u(0.2, 0.26), u(0.15, 0.19), u(0.02, 0.04)),
        S.tray(u(0.26, 0.3), u(0.18, 0.22)),
        S.board(u(0.34, 0.4), u(0.22, 0.26), u(0.012, 0.02)),
    ]
    supports = [
        m.at(x + u(-0.02, 0.02), y + u(-0.02, 0.02), u(-0.3, 0.3)) for m, (x, y) in zip(made, zones)
    ]
    objects = list(supports)
    for support in supports:
        lx, ly = support.params["sx"], support.params["sy"]
        c, s_ = np.cos(support.yaw), np.sin(support.yaw)
        placed: list[S.Shape] = []
        for _ in range(2):
            for _ in range(100):  # two objects standing on the support, apart
                obj = _random_object(rng, tall=0.12)
                ox, oy = u(-0.3, 0.3) * lx, u(-0.3, 0.3) * ly
                base = S.tray_floor(support) if support.type == "tray" else support.top_z
                moved = replace(
                    obj.at(
                        support.x + c * ox - s_ * oy, support.y + s_ * ox + c * oy, u(0, 2 * np.pi)
                    ),
                    base=base,
                )
                inner = support.footprint().buffer(-0.015)
                fp = moved.footprint()
                if inner.contains(fp) and all(fp.distance(p.footprint()) > 0.03 for p in placed):
                    placed.append(moved)
                    break
        objects += placed
    objects += _scatter(
        [_random_object(rng) for _ in range(3)], rng, (-0.42, 0.42, -0.32, 0.32), placed=objects
    )
    board = [s for s in supports if s.type == "board"]
    # Every other seed looks closely at the board, so it fills more of the view than the table.
    near = board and seed % 2 == 1
    camera = (
        _aimed(rng, (board[0].x, board[0].y, 0.0), distance=(0.5, 0.6))
        if near
        else _aimed(rng, _centre(objects))
    )
    return render_scene(objects, camera, BENCH_NOISE, seed, name=f"flat_support_s{seed}")


def table_edge(seed: int = 0) -> tuple[Cloud, dict]:
    """Objects near the table's far edge, seen from the near side, with the floor 0.74 m
    below, a cabinet standing on it beyond the edge (its top near the table's height) and a
    metal rig beside the table."""
    rng = np.random.default_rng(seed)
    room = Room(table=S.table(1.0, 0.7), floor=S.floor(TABLE_HEIGHT))
    objects = _scatter([_random_object(rng) for _ in range(5)], rng, (-0.4, 0.4, 0.0, 0.3))
    cabinet = replace(
        S.cabinet(rng.uniform(0.5, 0.8), 0.4, TABLE_HEIGHT + rng.uniform(-0.1, 0.15)).at(
            rng.uniform(-0.3, 0.3), 0.35 + rng.uniform(0.25, 0.4)
        ),
        base=-TABLE_HEIGHT,
    )
    rig = replace(S.rig().at(rng.choice([-1, 1]) * rng.uniform(0.7, 0.8), 0.1), base=-TABLE_HEIGHT)
    camera = Camera.oblique(
        rng.uniform(0.8, 1.0),
        rng.uniform(50.0, 60.0),
        azimuth_deg=rng.uniform(-15.0, 15.0),
        target=(0.0, 0.3, 0.0),
    )
    return render_scene(
        objects,
        camera,
        BENCH_NOISE,
        seed,
        room=room,
        distractors=[cabinet, rig],
        name=f"table_edge_s{seed}",
    )


def robot_arm(seed: int = 0) -> tuple[Cloud, dict]:
    """Objects on the table and a robot's arm and open gripper hanging over it from the
    image border, fingertips 3 to 15 cm above the table."""
    rng = np.random.default_rng(seed)
    objects = _scatter([_random_object(rng) for _ in range(6)], rng, (-0.3, 0.3, -0.2, 0.2))
    camera = _aimed(rng, (0.0, 0.0, 0.0), distance=(0.75, 0.9), tilt=(20.0, 40.0))
    # The arm reaches in from the camera's right, above the table and clear of the objects.
    right = camera.rotation[:, 0]
    side = np.arctan2(right[1], right[0])
    arm = S.robot_gripper(reach=0.6)
    for _ in range(200):
        x = 0.25 * np.cos(side) + rng.uniform(-0.08, 0.08)
        y = 0.25 * np.sin(side) + rng.uniform(-0.15, 0.15)
        placed = replace(arm.at(x, y, side + np.pi), base=rng.uniform(0.03, 0.15))
        fp = placed.footprint()
        if all(fp.distance(o.footprint()) > 0.02 for o in objects):
            break
    return render_scene(
        objects, camera, BENCH_NOISE, seed, distractors=[placed], name=f"robot_arm_s{seed}"
    )


def touching_cylinders(seed: int = 0) -> tuple[Cloud, dict]:
    """Pairs and a triple of same-height cans and cylinders standing rim to rim."""
    rng = np.random.default_rng(seed)
    objects: list[S.Shape] = []
    for group in (2, 2, 3):
        height = rng.uniform(0.06, 0.13)
        radii = (
            rng.uniform(0.025, 0.04, group)
            if rng.random() < 0.5
            else np.full(group, rng.uniform(0.025, 0.04))
        )
        for _ in range(200):
            x, y = rng.uniform(-0.3, 0.3), rng.uniform(-0.22, 0.22)
            heading = rng.uniform(0, 2 * np.pi)
            members = [S.cylinder(radii[0], height, name="tin").at(x, y)]
            for k in range(1, group):  # each touches the one before it
                prev = members[-1]
                a = heading + rng.uniform(-0.6, 0.6)
                d = radii[k - 1] + radii[k]
                members.append(
                    S.cylinder(radii[k], height, name="tin").at(
                        prev.x + d * np.cos(a), prev.y + d * np.sin(a)
                    )
                )
            fps = [m.footprint() for m in members]
            if all(all(f.distance(o.footprint()) > 0.03 for o in objects) for f in fps) and all(
                abs(m.x) < 0.42 and abs(m.y) < 0.32 for m in members
            ):
                objects += members
                break
    objects = _paint(objects, rng)
    objects += _scatter(
        [_random_object(rng) for _ in range(2)], rng, (-0.4, 0.4, -0.3, 0.3), placed=objects
    )
    return render_scene(
        objects,
        _aimed(rng, _centre(objects)),
        BENCH_NOISE,
        seed,
        name=f"touching_cylinders_s{seed}",
    )


def _flush_pair(rng, x: float, y: float, yaw: float) -> list[S.Shape]:
    """Two boxes of one height and depth standing flush side by side: one box's shape."""
    u = rng.uniform
    sx, sy, sz = u(0.05, 0.1), u(0.04, 0.07), u(0.04, 0.1)
    a = S.box(sx, sy, sz).at(x, y, yaw)
    sx2 = u(0.05, 0.1)
    d = (sx + sx2) / 2
    return [a, S.box(sx2, sy, sz).at(x + d * np.cos(yaw), y + d * np.sin(yaw), yaw)]


def touching_boxes(seed: int = 0) -> tuple[Cloud, dict]:
    """Two boxes of one height flush side by side, a box stacked flush on another of the
    same footprint, one stacked off-centre on a larger one, and one leaning on a box."""
    rng = np.random.default_rng(seed)
    u = rng.uniform
    objects: list[S.Shape] = []

    def free(group):
        return all(
            all(g.footprint().distance(o.footprint()) > 0.04 for o in objects) for g in group
        ) and all(abs(g.x) < 0.4 and abs(g.y) < 0.3 for g in group)

    def flush_pair(x, y, yaw):
        return _flush_pair(rng, x, y, yaw)

    def flush_stack(x, y, yaw):
        sx, sy = u(0.05, 0.08), u(0.04, 0.07)
        a = S.box(sx, sy, u(0.04, 0.08)).at(x, y, yaw)
        return [a, S.box(sx, sy, u(0.03, 0.06)).on(a)]

    def offset_stack(x, y, yaw):
        a = S.box(u(0.12, 0.16), u(0.08, 0.1), u(0.04, 0.07)).at(x, y, yaw)
        return [
            a,
            S.box(u(0.05, 0.07), u(0.04, 0.06), u(0.03, 0.06)).on(
                a, u(-0.02, 0.02), u(-0.01, 0.01), yaw + u(-0.5, 0.5)
            ),
        ]

    def leaning(x, y, yaw):
        a = S.box(u(0.06, 0.08), u(0.06, 0.09), u(0.1, 0.14)).at(x, y, yaw)
        lean = S.box(u(0.03, 0.045), u(0.05, 0.07), u(0.1, 0.13)).tilted(
            pitch=np.radians(u(15.0, 25.0))
        )
        # its top edge rests on the standing box's side: move it in along the box's -x
        c, s_ = np.cos(yaw), np.sin(yaw)
        for gap in np.linspace(0.2, 0.0, 401):
            moved = lean.at(x - c * gap, y - s_ * gap, yaw)
            reach = (moved.world_vertices()[:, :2] - [x, y]) @ [c, s_]
            if reach.max() >= -a.params["sx"] / 2:
                return [a, lean.at(x - c * (gap + 0.0005), y - s_ * (gap + 0.0005), yaw)]
        return [a]

    for make in (flush_pair, flush_stack, offset_stack, leaning):
        for _ in range(300):
            group = make(u(-0.32, 0.32), u(-0.22, 0.22), u(0, 2 * np.pi))
            if free(group):
                objects += group
                break
    return render_scene(
        _paint(objects, rng),
        _aimed(rng, _centre(objects)),
        BENCH_NOISE,
        seed,
        name=f"touching_boxes_s{seed}",
    )


def containers_oblique(seed: int = 0) -> tuple[Cloud, dict]:
    """Bowls and mugs (with and without handles) seen 45 to 70 degrees from the vertical."""
    rng = np.random.default_rng(seed)
    u = rng.uniform
    kinds = [S.bowl(u(0.05, 0.1), u(0.035, 0.06), 0.004) for _ in range(2)] + [
        S.mug(u(0.03, 0.045), u(0.07, 0.11), 0.004, u(0.0, 0.03)) for _ in range(3)
    ]
    objects = _scatter(kinds, rng, (-0.3, 0.3, -0.15, 0.2), gap=0.04)
    camera = _aimed(rng, _centre(objects), distance=(0.6, 0.8), tilt=(45.0, 70.0))
    return render_scene(objects, camera, BENCH_NOISE, seed, name=f"containers_oblique_s{seed}")


def low_flat(seed: int = 0) -> tuple[Cloud, dict]:
    """Objects 1 to 3 cm tall: a clamp, scissors, a marker lying down, flat boxes, a puck."""
    rng = np.random.default_rng(seed)
    u = rng.uniform
    kinds = [
        S.clamp(height=u(0.015, 0.03)),
        S.scissors(),
        S.marker(u(0.007, 0.01)),
        S.box(u(0.06, 0.1), u(0.03, 0.06), u(0.01, 0.02), name="flat_box"),
        S.box(u(0.04, 0.07), u(0.02, 0.04), u(0.015, 0.03), name="eraser"),
        S.cylinder(u(0.02, 0.035), u(0.012, 0.025), name="puck"),
    ]
    objects = _scatter(kinds, rng, (-0.3, 0.3, -0.2, 0.2))
    camera = _aimed(rng, _centre(objects), distance=(0.6, 0.8))
    return render_scene(objects, camera, BENCH_NOISE, seed, name=f"low_flat_s{seed}")


def dense_clutter(seed: int = 0) -> tuple[Cloud, dict]:
    """20 to 24 objects of every kind close together, some touching."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(20, 25))
    low = [S.clamp(), S.marker(), S.scissors()]
    objects = _scatter(
        low + [_random_object(rng, tall=0.12) for _ in range(n + 10)],
        rng,
        (-0.4, 0.4, -0.3, 0.3),
        gap=0.012,
    )[:n]
    return render_scene(
        objects,
        _aimed(rng, _centre(objects), tilt=(30.0, 45.0)),
        BENCH_NOISE,
        seed,
        name=f"dense_clutter_s{seed}",
    )


def printed(seed: int = 0) -> tuple[Cloud, dict]:
    """Boxes, cans and cylinders apart, each printed with one of the patterns of
    shapes.PRINTS in a colour of its own, and a pair of printed boxes standing flush."""
    rng = np.random.default_rng(seed)
    u = rng.uniform
    patterns = sorted(S.PRINTS)
    shapes = [S.box(u(0.05, 0.12), u(0.04, 0.075), u(0.05, 0.12)) for _ in range(3)]
    shapes += [
        S.can(),
        S.cylinder(u(0.025, 0.04), u(0.06, 0.12)),
        S.cylinder(u(0.025, 0.04), u(0.06, 0.12)),
    ]
    x, y, yaw = u(-0.25, 0.25), u(-0.18, 0.18), u(0, 2 * np.pi)
    pair = _paint(_flush_pair(rng, x, y, yaw), rng)
    objects = pair + _scatter(_paint(shapes, rng), rng, (-0.35, 0.35, -0.25, 0.25), pair)
    objects = [
        o.printed(patterns[k % len(patterns)], rng.integers(40, 230, 3))
        for k, o in enumerate(objects)
    ]
    return render_scene(
        objects, _aimed(rng, _centre(objects)), BENCH_NOISE, seed, name=f"printed_s{seed}"
    )


FAILURE_MODES: dict[str, Callable[[int], tuple[Cloud, dict]]] = {
    "flat_support": flat_support,
    "table_edge": table_edge,
    "robot_arm": robot_arm,
    "touching_cylinders": touching_cylinders,
    "touching_boxes": touching_boxes,
    "containers_oblique": containers_oblique,
    "low_flat": low_flat,
    "dense_clutter": dense_clutter,
    "printed": printed,
}
