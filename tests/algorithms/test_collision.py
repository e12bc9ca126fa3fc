"""The gripper's boxes, what they count as a collision, its opening and its reach.

Points are mostly placed in the grasp frame (x down the approach, y along the closing axis)
and mapped to a world with z up and the table at z = 0, so each test reads in the terms of
the box table in topgrasp.algorithms.collision.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from topgrasp.algorithms.collision import (
    FACE_TOLERANCE,
    collisions,
    gripper_boxes,
    opening_ok,
    past_itself,
    reach_depth,
    to_grasp_frame,
)
from topgrasp.errors import ConfigError
from topgrasp.gripper import Gripper

G = Gripper()
L, H, F, T, M = (G.finger_length, G.hand_depth, G.finger_width, G.finger_thickness, G.max_opening)

# A top grasp on an object whose top is 0.1 m above the table: approach straight down,
# closing along world x, so the grasp frame's z is world -y.
CENTER = np.array([0.3, -0.2, 0.1])
APPROACH = np.array([0.0, 0.0, -1.0])
CLOSING = np.array([1.0, 0.0, 0.0])
WIDTH, DEPTH = 0.04, 0.02


def world(local, center=CENTER, approach=APPROACH, closing=CLOSING):
    """(N, 3) grasp-frame points in the world (the inverse of to_grasp_frame)."""
    rot = np.stack([approach, closing, np.cross(approach, closing)])
    return np.atleast_2d(local) @ rot + center


def count(points, width=WIDTH, depth=DEPTH, clearance=0.0, gripper=G):
    """Collisions of the one standard grasp with (N, 3) world points."""
    return int(
        collisions(
            points,
            CENTER[None],
            APPROACH[None],
            CLOSING[None],
            [width],
            [depth],
            gripper,
            clearance,
        )[0]
    )


def grown(box, c):
    return box + np.array([[-c], [c]])


def reference(obstacles, centers, approaches, closings, widths, depths, gripper, clearance):
    """Brute force, straight from the documented rule: every point against every grasp."""
    out = []
    for center, a, cl, w, d in zip(centers, approaches, closings, widths, depths):
        p = to_grasp_frame(obstacles, center, a, cl)
        boxes = gripper_boxes(gripper, w, d)
        inside = [
            np.all((p >= grown(b, clearance)[0]) & (p <= grown(b, clearance)[1]), axis=1)
            for b in boxes
        ]
        ay = np.abs(p[:, 1])
        inner = ay > w / 2 + FACE_TOLERANCE  # the fingers' inner faces are not grown
        gap = (p[:, 0] > d - gripper.finger_length) & ~inner
        out.append(np.count_nonzero(((inside[0] | inside[1]) & inner) | (inside[2] & ~gap)))
    return np.array(out)


def random_axes(rng, k):
    a = rng.normal(size=(k, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    c = np.cross(a, rng.normal(size=(k, 3)))
    return a, c / np.linalg.norm(c, axis=1, keepdims=True)


# --- the fingers -------------------------------------------------------------------------


@pytest.mark.parametrize("side", [1, -1])
def test_point_just_outside_a_fingers_outer_face_needs_clearance_to_count(side):
    outer = WIDTH / 2 + F
    point = world([DEPTH - L / 2, side * (outer + 0.001), 0.0])
    assert count(point, clearance=0.0) == 0
    assert count(point, clearance=0.003) == 1
    # Just inside the outer face it counts with no clearance at all.
    assert count(world([DEPTH - L / 2, side * (outer - 0.001), 0.0]), clearance=0.0) == 1


@pytest.mark.parametrize("clearance", [0.0, 0.002, 0.003, 0.01])
def test_points_between_the_fingers_never_count(clearance):
    rng = np.random.default_rng(1)
    n = 5000
    local = np.c_[
        rng.uniform(DEPTH - L + 1e-6, DEPTH + 0.02, n),  # up to the palm
        rng.uniform(-WIDTH / 2, WIDTH / 2, n),
        rng.uniform(-0.1, 0.1, n),
    ]  # any z
    # The contacts themselves, exactly on the inner faces, and a top surface at x = 0.
    contacts = world([[0.0, -WIDTH / 2, 0.0], [0.0, WIDTH / 2, 0.0]])
    assert np.allclose(contacts.mean(axis=0), CENTER)
    top = world(
        np.c_[np.zeros(400), rng.uniform(-WIDTH / 2, WIDTH / 2, 400), rng.uniform(-0.05, 0.05, 400)]
    )
    assert count(np.vstack([world(local), contacts, top]), clearance=clearance) == 0


def test_inner_face_is_not_grown_but_the_finger_starts_right_after_it():
    # 0.1 mm past the inner face, inside the finger: counts with any clearance.
    assert count(world([DEPTH - 0.01, WIDTH / 2 + 1e-4, 0.0]), clearance=0.0) == 1
    # 0.1 mm short of it (the object's side): never, even with a large clearance.
    assert count(world([DEPTH - 0.01, WIDTH / 2 - 1e-4, 0.0]), clearance=0.01) == 0


def test_point_beside_a_finger_along_z_needs_clearance():
    point = world([DEPTH - L / 2, WIDTH / 2 + F / 2, T / 2 + 0.001])
    assert count(point, clearance=0.0) == 0
    assert count(point, clearance=0.002) == 1


def test_point_below_the_fingertips_does_not_count():
    under_finger = lambda dx: world([DEPTH + dx, WIDTH / 2 + F / 2, 0.0])
    assert count(under_finger(0.003), clearance=0.002) == 0
    assert count(under_finger(0.001), clearance=0.002) == 1
    assert count(under_finger(1e-4), clearance=0.0) == 0
    assert count(under_finger(-1e-4), clearance=0.0) == 1


# --- the hand ----------------------------------------------------------------------------


def test_point_in_the_hand_counts():
    assert count(world([DEPTH - L - H / 2, 0.0, 0.0])) == 1
    assert count(world([DEPTH - L - H - 0.001, 0.0, 0.0]), clearance=0.0) == 0
    assert count(world([DEPTH - L - H - 0.001, 0.0, 0.0]), clearance=0.002) == 1


def test_hand_keeps_its_width_when_the_fingers_close():
    beside = world([DEPTH - L - 0.01, M / 2 + F - 0.001, 0.0])
    assert count(beside, width=0.01) == 1
    # Level with the fingers, the same y is clear of a narrow grasp's fingers.
    assert count(world([DEPTH - L / 2, M / 2 + F - 0.001, 0.0]), width=0.01, clearance=0.002) == 0


def test_palm_is_grown_downwards_only_outside_the_gap():
    below_palm = DEPTH - L + 0.001
    outside = world([below_palm, WIDTH / 2 + F + 0.005, 0.0])  # beside the fingers
    inside = world([below_palm, 0.0, 0.0])  # between them
    assert count(outside, clearance=0.0) == 0
    assert count(outside, clearance=0.002) == 1
    assert count(inside, clearance=0.002) == 0
    # Just above the palm, between the fingers, is the hand's.
    assert count(world([DEPTH - L - 1e-6, 0.0, 0.0])) == 1


# --- the table ---------------------------------------------------------------------------


def table_grid(z, half=0.2, spacing=0.002):
    xs = np.arange(-half, half + 1e-12, spacing)
    x, y = np.meshgrid(xs + CENTER[0], xs + CENTER[1])
    return np.c_[x.ravel(), y.ravel(), np.full(x.size, z)]


def test_table_below_the_fingertips_is_free_and_above_them_is_not():
    tips = CENTER[2] - DEPTH  # fingertips' height above the table
    assert count(table_grid(tips - 0.01), clearance=0.002) == 0
    raised = count(table_grid(tips + 0.001), clearance=0.002)
    # Both fingers' footprints (grown by the clearance) on a 2 mm grid, none of the gap.
    assert raised > 0
    footprint = 2 * (F + 0.002) * (T + 0.004)
    assert raised == pytest.approx(footprint / 0.002**2, rel=0.5)


def test_reach_depth_keeps_the_fingertips_above_the_table():
    # A short object: 25 mm tall, so the fingertips stop 5 mm above the table.
    top = 0.025
    depth = reach_depth(top, G, desired=np.inf)
    assert depth == pytest.approx(top - 0.005)
    table = table_grid(CENTER[2] - top)
    assert count(table, depth=depth, clearance=0.002) == 0
    assert count(table, depth=top + 0.001, clearance=0.002) > 0


# --- the frame -----------------------------------------------------------------------------


def test_to_grasp_frame_axes():
    pts = np.vstack(
        [CENTER, CENTER + APPROACH, CENTER + CLOSING, CENTER + np.cross(APPROACH, CLOSING)]
    )
    assert np.allclose(
        to_grasp_frame(pts, CENTER, APPROACH, CLOSING), [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    )
    local = np.random.default_rng(0).normal(size=(10, 3))
    assert np.allclose(to_grasp_frame(world(local), CENTER, APPROACH, CLOSING), local)


@pytest.mark.parametrize(
    "approach, closing",
    [
        ([0, 0, -2.0], [1.0, 0, 0]),  # not unit
        ([0, 0, -1.0], [0.8, 0, 0.6]),  # not orthogonal
    ],
)
def test_non_orthonormal_axes_are_refused(approach, closing):
    with pytest.raises(ValueError):
        to_grasp_frame(np.zeros((1, 3)), CENTER, approach, closing)
    with pytest.raises(ValueError):
        collisions(np.zeros((1, 3)), CENTER[None], [approach], [closing], [WIDTH], [DEPTH], G)


def test_bad_arguments_are_refused():
    args = (np.zeros((1, 3)), CENTER[None], APPROACH[None], CLOSING[None])
    with pytest.raises(ValueError):
        collisions(*args, [WIDTH], [np.nan], G)
    with pytest.raises(ValueError):
        collisions(*args, [-0.01], [DEPTH], G)
    with pytest.raises(ValueError):
        collisions(*args, [WIDTH], [DEPTH], G, clearance=-0.001)
    with pytest.raises(ValueError):
        collisions(*args, [WIDTH, WIDTH], [DEPTH, DEPTH], G)


def test_empty_inputs():
    assert collisions(
        np.zeros((0, 3)), CENTER[None], APPROACH[None], CLOSING[None], [WIDTH], [DEPTH], G
    ).tolist() == [0]
    out = collisions(
        np.ones((5, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), [], [], G
    )
    assert out.shape == (0,) and out.dtype == np.int64


def test_nan_obstacle_rows_are_ignored():
    pts = np.vstack([world([DEPTH - L - H / 2, 0, 0]), [np.nan, 0, 0], [np.inf, 1, 1]])
    assert count(pts) == 1


# --- the scene as a whole --------------------------------------------------------------------


def random_scene(seed, k=40, n=20000):
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-0.15, 0.15, (k, 3))
    approaches, closings = random_axes(rng, k)
    widths = rng.uniform(0.0, 0.1, k)  # some wider than max_opening
    depths = rng.uniform(0.0, L, k)
    obstacles = rng.uniform(-0.25, 0.25, (n, 3))
    return obstacles, centers, approaches, closings, widths, depths


@pytest.mark.parametrize("clearance", [0.0, 0.003])
def test_counts_match_brute_force(clearance):
    scene = random_scene(3)
    got = collisions(*scene, G, clearance)
    assert got.dtype == np.int64
    assert np.count_nonzero(got) > len(got) // 2  # the test means something
    assert np.array_equal(got, reference(*scene, G, clearance))


def test_rigid_motion_of_the_whole_scene_gives_identical_counts():
    obstacles, centers, approaches, closings, widths, depths = random_scene(4)
    before = collisions(obstacles, centers, approaches, closings, widths, depths, G, 0.002)
    assert len(np.unique(before)) > 5
    rot = Rotation.from_rotvec([0.4, -1.1, 2.0]).as_matrix()
    shift = np.array([1.5, -0.7, 0.3])
    moved = lambda p: p @ rot.T + shift
    after = collisions(
        moved(obstacles),
        moved(centers),
        approaches @ rot.T,
        closings @ rot.T,
        widths,
        depths,
        G,
        0.002,
    )
    assert np.array_equal(before, after)


def test_each_grasp_is_counted_on_its_own():
    obstacles, centers, approaches, closings, widths, depths = random_scene(5, k=12)
    together = collisions(obstacles, centers, approaches, closings, widths, depths, G)
    alone = [
        collisions(
            obstacles,
            centers[i : i + 1],
            approaches[i : i + 1],
            closings[i : i + 1],
            widths[i : i + 1],
            depths[i : i + 1],
            G,
        )[0]
        for i in range(12)
    ]
    assert together.tolist() == alone


def test_fingers_opened_past_max_opening_are_still_tested():
    wide = 0.2  # far outside the hand; opening_ok refuses it
    point = world([DEPTH - L / 2, wide / 2 + F / 2, 0.0])
    assert count(point, width=wide) == 1
    assert not opening_ok([wide], G)[0]


# --- the boxes -------------------------------------------------------------------------------


@pytest.mark.parametrize("width, depth", [(WIDTH, DEPTH), (0.0, 0.0), (M, L), (0.01, 0.035)])
def test_gripper_boxes_match_what_collisions_tests(width, depth):
    boxes = gripper_boxes(G, width, depth)
    assert boxes.shape == (3, 2, 3)
    assert np.all(boxes[:, 0] < boxes[:, 1])
    f0, f1, hand = boxes
    assert np.allclose(f0[1, 1], -width / 2) and np.allclose(f1[0, 1], width / 2)
    assert np.allclose(f0[:, 0], [depth - L, depth]) and np.allclose(f1[:, 0], f0[:, 0])
    assert np.allclose(hand[:, 0], [depth - L - H, depth - L])
    assert np.allclose(hand[:, 1], [-M / 2 - F, M / 2 + F])
    assert np.allclose(boxes[:, :, 2], [-T / 2, T / 2])
    for box in boxes:
        assert count(world(box.mean(axis=0)), width=width, depth=depth) == 1
        # Just outside each corner (diagonally) is free without clearance.
        for corner, sign in ((box[0], -1), (box[1], 1)):
            assert count(world(corner + sign * 1e-4), width=width, depth=depth) == 0


def test_gripper_box_volumes_match_counts_on_a_dense_grid():
    """A dense grid around the grasp: the count is the boxes' volume over the cell volume."""
    step = 0.001
    xs = np.arange(-0.1, 0.1, step) + step / 2
    ys = np.arange(-0.07, 0.07, step) + step / 2
    zs = np.arange(-0.02, 0.02, step) + step / 2
    local = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1).reshape(-1, 3)
    boxes = gripper_boxes(G, WIDTH, DEPTH)
    volume = np.prod(boxes[:, 1] - boxes[:, 0], axis=1).sum()
    assert count(world(local)) == pytest.approx(volume / step**3, rel=0.02)


# --- opening and reach -----------------------------------------------------------------------


def test_opening_ok():
    widths = [-0.001, 0.0, 0.04, M, M + 1e-4, np.nan]
    assert opening_ok(widths, G).tolist() == [False, True, True, True, False, False]
    narrow = Gripper(min_opening=0.01)
    assert opening_ok([0.005, 0.01, 0.05], narrow).tolist() == [False, True, True]


def test_reach_depth_clamps():
    assert reach_depth(0.2, G, desired=0.03) == pytest.approx(0.03)  # as asked
    assert reach_depth(0.2, G, desired=0.3) == pytest.approx(L)  # finger length
    assert reach_depth(0.2, G, desired=np.inf) == pytest.approx(L)
    assert reach_depth(0.03, G, desired=0.04) == pytest.approx(0.025)  # table clearance
    assert reach_depth(0.03, G, 0.04, table_clearance=0.01) == pytest.approx(0.02)
    assert reach_depth(0.003, G, desired=0.04) == 0.0  # never below 0
    assert reach_depth(0.2, G, desired=-0.01) == 0.0
    with pytest.raises(ValueError):
        reach_depth(np.nan, G, 0.02)


def test_reach_depth_per_grasp():
    # One depth per grasp centre: a lying marker's contacts sit lower than its top, and each
    # grasp's fingertips stop 5 mm above the table under its own centre.
    heights = np.array([0.2, 0.03, 0.012, 0.006, 0.003])
    depth = reach_depth(heights, G, desired=0.02)
    assert isinstance(depth, np.ndarray) and depth.shape == (5,)
    assert depth == pytest.approx([0.02, 0.02, 0.007, 0.001, 0.0])
    assert isinstance(reach_depth(0.012, G, desired=0.02), float)
    with pytest.raises(ValueError):
        reach_depth(np.array([0.02, np.nan]), G, 0.02)


def test_gripper_refuses_impossible_sizes():
    with pytest.raises(ConfigError):
        Gripper(finger_width=0.0)
    with pytest.raises(ConfigError):
        Gripper(min_opening=0.1, max_opening=0.085)


# --- the object in its own way ------------------------------------------------------------


def passing(own_local, width=WIDTH, depth=DEPTH, margin=0.003):
    """(opening, depth) of the standard grasp past an object's own grasp-frame points."""
    openings, depths = past_itself(
        world(own_local),
        CENTER[None],
        APPROACH[None],
        CLOSING[None],
        [width],
        [depth],
        G,
        clearance=0.002,
        margin=margin,
    )
    return float(openings[0]), float(depths[0])


def ring(radius, x, n=64):
    """Grasp-frame points of a horizontal circle of `radius` at depth x below the contacts
    (a can's body seen all round), centred on the grasp."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([np.full(n, x), radius * np.cos(a), radius * np.sin(a)])


def test_the_fingers_open_past_a_body_wider_than_the_contacts():
    # contacts 40 mm apart on a lid; 10 mm below it the body is 56 mm across
    own = np.vstack([ring(0.020, 0.0), ring(0.028, 0.010)])
    assert passing(own) == pytest.approx((0.056, DEPTH), abs=1e-4)


def test_points_within_the_margin_of_the_contacts_are_their_own_face():
    # the sides of a box, 2 mm out by the noise: neither wider nor shallower
    own = np.vstack([ring(0.020, 0.0), ring(0.022, 0.010)])
    assert passing(own) == (WIDTH, DEPTH)


def test_a_bulge_below_the_fingertips_or_beside_the_fingers_is_not_in_the_way():
    below = ring(0.028, DEPTH + 0.01)
    beside = np.array([[0.01, 0.028, T / 2 + 0.01], [0.01, -0.028, -(T / 2 + 0.01)]])
    assert passing(np.vstack([below, beside])) == (WIDTH, DEPTH)


def test_past_an_object_wider_than_the_gripper_the_fingers_stop_above_it():
    # a flare from 40 to 120 mm across, 5 to 15 mm below the contacts: no opening passes it
    radii, heights = np.linspace(0.02, 0.06, 17), np.linspace(0.005, 0.015, 17)
    flare = [ring(r, x) for r, x in zip(radii, heights)]
    width, depth = passing(np.vstack([ring(0.020, 0.0), *flare]))
    first = heights[np.argmax(radii > WIDTH / 2 + 0.003)]  # the first ring beyond the margin
    assert width == WIDTH
    assert depth == pytest.approx(first - 0.002, abs=1e-9)


def test_a_finger_inside_a_bowl_stops_above_its_curving_inside():
    # a rim pinch: the inner finger (at -y) over the bowl's inside, which curves in under
    # it 8 mm below the rim; opening wider would only take it further in
    inside = np.column_stack([np.full(50, 0.008), -np.linspace(0.006, 0.08, 50), np.zeros(50)])
    width, depth = passing(inside, width=0.004)
    assert width == 0.004 and depth == pytest.approx(0.006, abs=1e-9)
