"""The convex pieces of the synthetic shapes (Shape.parts, meshes.*_parts), which a physics
engine collides one hull at a time, and rebuilding shapes from their ground truth.

Object frame, metres: a piece is (k, 3) points whose convex hull is one piece of the solid.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull

from topgrasp.synth import shapes as S
from topgrasp.synth.failure_modes import _random_shape
from topgrasp.synth.meshes import convex_polygons, signed_volume

SAMPLES = Path(__file__).resolve().parents[2] / "data" / "samples"

# Every kind at its defaults (the floor, one quad, has no solid).
DEFAULTS = {
    "cylinder": S.cylinder,
    "can": S.can,
    "box": S.box,
    "bowl": S.bowl,
    "mug": S.mug,
    "banana": S.banana,
    "lshape": S.lshape,
    "book": S.book,
    "board": S.board,
    "tray": S.tray,
    "marker": S.marker,
    "scissors": S.scissors,
    "clamp": S.clamp,
    "robot_arm": S.robot_gripper,
    "cabinet": S.cabinet,
    "rig": S.rig,
    "table": S.table,
}

# What a physics engine can afford per default shape (its speed goes with the pieces).
MOST_PIECES = {"bowl": 150, "mug": 150, "banana": 50, "rig": 12, "tray": 5, "robot_arm": 5}


def random_shapes(seed: int) -> list[S.Shape]:
    """Shapes drawn the way failure_modes.py draws them: its _random_shape (every kind of
    object) and the ranges its scenes give the others (the widest bowls and mugs of
    containers_oblique, low_flat's clamp and marker, flat_support's supports, table_edge's
    cabinet)."""
    rng = np.random.default_rng(seed)
    u = rng.uniform
    shapes = [_random_shape(rng, tall) for tall in (0.15, 0.12) for _ in range(8)]
    shapes += [
        S.bowl(u(0.05, 0.1), u(0.035, 0.06), 0.004),
        S.mug(u(0.03, 0.045), u(0.07, 0.11), 0.004, u(0.0, 0.03)),
        S.clamp(height=u(0.015, 0.03)),
        S.marker(u(0.007, 0.01)),
        S.book(u(0.2, 0.26), u(0.15, 0.19), u(0.02, 0.04)),
        S.tray(u(0.26, 0.3), u(0.18, 0.22)),
        S.board(u(0.34, 0.4), u(0.22, 0.26), u(0.012, 0.02)),
        S.cabinet(u(0.5, 0.8), 0.4, 0.74 + u(-0.1, 0.15)),
        S.robot_gripper(reach=0.6),
    ]
    return shapes


def components(shape: S.Shape) -> list[tuple[np.ndarray, np.ndarray]]:
    """The closed meshes a shape's mesh was merged from (they share no vertex)."""
    t = shape.triangles
    n = len(shape.vertices)
    edges = coo_matrix((np.ones(2 * len(t)), (t[:, [0, 1]].ravel(), t[:, [1, 2]].ravel())), (n, n))
    _, label = connected_components(edges, directed=False)
    return [(shape.vertices, t[label[t[:, 0]] == c]) for c in np.unique(label[t[:, 0]])]


def winding(v: np.ndarray, t: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(P,) the winding number of a closed outward mesh about each point: 1 inside, 0
    outside, 2 where the surface folds over itself (a handle bent tighter than its
    radius); the solid angle of each triangle (Van Oosterom and Strackee) over 4 pi."""
    total = np.zeros(len(points))
    for k in range(0, len(t), 2048):
        tri = v[t[k : k + 2048]]  # (T, 3, 3)
        a, b, c = (tri[None, :, i, :] - points[:, None, :] for i in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
        det = np.einsum("ptk,ptk->pt", a, np.cross(b, c))
        dot = (
            la * lb * lc
            + np.einsum("ptk,ptk->pt", a, b) * lc
            + np.einsum("ptk,ptk->pt", b, c) * la
            + np.einsum("ptk,ptk->pt", c, a) * lb
        )
        total += 2.0 * np.arctan2(det, dot).sum(axis=1)
    return total / (4.0 * np.pi)


def signed_distance(shape: S.Shape, points: np.ndarray) -> np.ndarray:
    """(P,) metres from each object-frame point to the shape's solid, < 0 inside: the
    least over its closed meshes (they may overlap, like a mug's handle and wall). Open3D
    tells inside from outside by the parity of a ray's crossings, wrong where a surface
    folds over itself: a point it puts outside by more than 0.1 mm is asked the winding
    number."""
    import open3d as o3d

    out = np.full(len(points), np.inf)
    query = o3d.core.Tensor(np.asarray(points, np.float32))
    for v, t in components(shape):
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(
            o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(t.astype(np.uint32))
        )
        d = scene.compute_signed_distance(query).numpy().astype(float)
        far = np.flatnonzero(d > 1e-4)
        d[far[winding(v, t, points[far]) > 0.5]] *= -1.0
        out = np.minimum(out, d)
    return out


def errors(shape: S.Shape, rng) -> dict[str, float]:
    """What the pieces get wrong: the relative error of their total volume, the farthest a
    mesh vertex lies outside every piece, the farthest a point inside a piece lies outside
    the solid (metres)."""
    hulls = [ConvexHull(p) for p in shape.parts]
    volume = sum(h.volume for h in hulls) / signed_volume(shape.vertices, shape.triangles) - 1.0
    outside = np.full(len(shape.vertices), np.inf)
    samples = []
    for h in hulls:
        eq = h.equations  # unit outward normals n, offsets d: n . p + d > 0 outside
        outside = np.minimum(outside, (shape.vertices @ eq[:, :3].T + eq[:, 3]).max(axis=1))
        corners = h.points[h.vertices]
        # the hull's corners, and points on its edges, faces and inside it
        pick = rng.integers(0, len(corners), (64, 4))
        w = rng.dirichlet(np.full(4, 0.5), 64)
        samples += [corners, np.einsum("sk,skd->sd", w, corners[pick])]
    leave = signed_distance(shape, np.vstack(samples))
    return {
        "volume": float(volume),
        "missed": float(outside.max()),
        "leaves": float(leave.max()),
        "smallest": min(h.volume for h in hulls),
    }


def folded(shape: S.Shape) -> bool:
    """Whether a mug's handle bends tighter than its tube's 6 mm radius at its ends (a
    handle under about 11 mm: half an ellipse of semi-axes a along x, b along z bends with
    radius a^2 / b there), so its mesh folds over itself and encloses no solid there to
    hold the pieces to (they follow the tube's discs, whose union the fold leaves out)."""
    if shape.type != "mug" or shape.params["handle"] <= 0:
        return False
    p = shape.params
    a = p["handle"] + p["wall"] / 2.0 - 0.006
    return a**2 / (0.3 * p["height"]) < 0.006


def check(shape: S.Shape, rng) -> None:
    assert shape.parts, f"{shape.type}: no pieces"
    for p in shape.parts:
        assert p.ndim == 2 and p.shape[1] == 3 and p.dtype == np.float64
    e = errors(shape, rng)
    what = f"{shape.type} {shape.params}: {e}"
    assert e["smallest"] > 0.0, what  # every hull a solid, not a flat or a line
    assert abs(e["volume"]) <= 0.03, what  # overlaps and bridged hollows stay small
    assert e["missed"] <= 0.5e-3, what  # the pieces cover the surface
    assert e["leaves"] <= (2e-3 if folded(shape) else 1e-3), what  # and stay inside it


@pytest.mark.parametrize("kind", sorted(DEFAULTS))
def test_the_pieces_of_each_default_shape_are_its_solid(kind):
    shape = DEFAULTS[kind]()
    check(shape, np.random.default_rng(0))
    assert len(shape.parts) <= MOST_PIECES.get(kind, 2), f"{kind}: {len(shape.parts)} pieces"


@pytest.mark.parametrize("seed", range(4))
def test_the_pieces_of_randomly_drawn_shapes_are_their_solids(seed):
    rng = np.random.default_rng(100 + seed)
    for shape in random_shapes(seed):
        check(shape, rng)


def test_the_pieces_follow_the_shape_where_it_is_put():
    """Shape.at/on/tilted/printed move the shape, not its object-frame pieces."""
    bowl, book = S.bowl(), S.book()
    for moved in (
        bowl.at(0.1, 0.2, 0.3),
        bowl.on(book.at(0.0, 0.0)),
        bowl.tilted(0.2, 0.1),
        bowl.printed("band", (1, 2, 3)),
    ):
        assert moved.parts is bowl.parts


def test_an_l_is_two_rectangles_and_a_convex_outline_one_piece():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert len(convex_polygons(square)) == 1
    ell = S.lshape().top_outline[0]
    pieces = convex_polygons(ell)
    assert len(pieces) == 2
    import shapely

    areas = [shapely.Polygon(p).area for p in pieces]
    assert sum(areas) == pytest.approx(shapely.Polygon(ell).area, rel=1e-12)
    assert all(shapely.Polygon(p).exterior.is_ccw for p in pieces)
    assert len(S.can().parts) == 2  # its neck is narrower than the top of its shoulder


@pytest.fixture(scope="module")
def sidecars(tmp_path_factory) -> list[dict]:
    """The ground truth of every failure-mode scene (seed 0) and of the bundled samples."""
    from topgrasp.synth import write_failure_modes

    out = tmp_path_factory.mktemp("fm")
    paths = [p for p in write_failure_modes(out, seeds=range(1)) if p.suffix == ".json"]
    paths += sorted(SAMPLES.glob("*.gt.json"))
    return [json.loads(p.read_text()) for p in paths]


def test_shapes_rebuilt_from_the_ground_truth_stand_where_the_scene_had_them(sidecars):
    import shapely

    kinds = set()
    for gt in sidecars:
        for entry in gt["objects"] + gt["distractors"]:
            shape = S.from_ground_truth(entry)
            kinds.add(shape.type)
            where = f"{gt['name']}: {entry['name']}"
            assert shape.type == entry["type"] and shape.name == entry["name"], where
            assert shape.params == entry["params"], where
            np.testing.assert_allclose(shape.pose, entry["pose"]["matrix"], rtol=0, atol=1e-9)
            if "color" in entry:
                assert list(shape.color) == entry["color"], where
                assert shape.graspable == entry["graspable"], where
            if "footprint" in entry:  # the world vertices' outline seen from above
                fp = shapely.Polygon(entry["footprint"]["exterior"])
                assert shape.footprint().area == pytest.approx(fp.area, rel=1e-9), where
                assert shape.footprint().symmetric_difference(fp).area < 1e-9 * fp.area, where
            assert shape.parts
    # every kind a scene holds, distractors too
    assert {"book", "board", "tray", "robot_arm", "cabinet", "rig", "bowl", "mug"} <= kinds


def test_a_type_with_no_constructor_is_refused():
    entry = {"type": "teapot", "name": "teapot", "params": {}, "pose": {}}
    with pytest.raises(ValueError, match="teapot"):
        S.from_ground_truth(entry)
