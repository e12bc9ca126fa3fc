"""Splitting touching objects by colour (algorithms/colours.py): flush boxes of two colours
come apart; one object's print, lid or shading never cuts it."""

from __future__ import annotations

import numpy as np
import pytest

from topgrasp.algorithms.colours import split_by_colour
from topgrasp.synth.shapes import PRINTS

STEP = 0.003  # the points' spacing, a 3 mm voxel grid
SHADE = {"top": 1.0, "front": 0.7, "left": 0.5}  # faces lit differently


def box_surface(x0, y0, z0, sx, sy, sz):
    """(P, 3) points of a box's top, front (y = y0) and left (x = x0) faces, and each
    point's face."""

    def grid(a, b):
        xy = np.meshgrid(np.arange(0, a, STEP), np.arange(0, b, STEP))
        return np.stack(xy, -1).reshape(-1, 2)

    top = grid(sx, sy)
    front = grid(sx, sz)
    left = grid(sy, sz)
    points = np.vstack(
        [
            np.c_[x0 + top[:, 0], y0 + top[:, 1], np.full(len(top), z0 + sz)],
            np.c_[x0 + front[:, 0], np.full(len(front), y0), z0 + front[:, 1]],
            np.c_[np.full(len(left), x0), y0 + left[:, 0], z0 + left[:, 1]],
        ]
    )
    faces = np.repeat(["top", "front", "left"], [len(top), len(front), len(left)])
    return points, faces


def painted(faces, rgb):
    shade = np.array([SHADE[f] for f in faces])[:, None]
    return np.clip(np.asarray(rgb, float) * shade, 0, 255).round().astype(np.uint8)


def pieces(points, colors):
    out = split_by_colour(points, colors, [np.arange(len(points))], np.eye(4), min_points=100)
    return sorted(out, key=len)


def test_two_boxes_flush_side_by_side_of_two_colours_come_apart():
    a, fa = box_surface(0.0, 0.0, 0.0, 0.07, 0.05, 0.06)
    b, fb = box_surface(0.07, 0.0, 0.0, 0.05, 0.05, 0.06)
    keep = ~(fb == "left")  # b's left face is hidden against a's side
    b, fb = b[keep], fb[keep]
    points = np.vstack([a, b])
    colors = np.vstack([painted(fa, (200, 60, 50)), painted(fb, (60, 90, 200))])
    got = pieces(points, colors)
    assert len(got) == 2
    truth = np.r_[np.zeros(len(a), bool), np.ones(len(b), bool)]
    assert all(
        truth[p].mean() in (0.0, 1.0) or min(truth[p].mean(), 1 - truth[p].mean()) < 0.02
        for p in got
    )


def test_a_box_stacked_flush_on_another_of_another_colour_comes_off():
    low, fl = box_surface(0.0, 0.0, 0.0, 0.08, 0.06, 0.05)
    keep = fl != "top"  # hidden under the upper box
    low, fl = low[keep], fl[keep]
    up, fu = box_surface(0.0, 0.0, 0.05, 0.08, 0.06, 0.04)
    points = np.vstack([low, up])
    colors = np.vstack([painted(fl, (40, 160, 60)), painted(fu, (220, 200, 40))])
    got = pieces(points, colors)
    assert len(got) == 2
    assert {len(p) for p in got} == {len(low), len(up)}


def test_one_colour_lit_differently_on_each_face_stays_whole():
    points, faces = box_surface(0.0, 0.0, 0.0, 0.12, 0.05, 0.06)
    assert len(pieces(points, painted(faces, (180, 120, 60)))) == 1


@pytest.mark.parametrize("pattern", sorted(PRINTS))
def test_what_is_printed_on_one_box_does_not_cut_it(pattern):
    points, faces = box_surface(0.0, 0.0, 0.0, 0.12, 0.07, 0.1)
    colors = painted(faces, (200, 190, 170))
    printed = PRINTS[pattern](
        points - [0.06, 0.035, 0.0], np.array([-0.06, -0.035, 0.0]), np.array([0.06, 0.035, 0.1])
    )
    assert 0 < printed.mean() < 1
    colors[printed] = painted(faces[printed], (30, 60, 170))
    assert len(pieces(points, colors)) == 1


def test_dark_points_say_nothing_of_colour():
    a, fa = box_surface(0.0, 0.0, 0.0, 0.07, 0.05, 0.06)
    b, fb = box_surface(0.07, 0.0, 0.0, 0.05, 0.05, 0.06)
    colors = np.vstack([painted(fa, (20, 5, 5)), painted(fb, (5, 5, 25))])  # both near black
    assert len(pieces(np.vstack([a, b]), colors)) == 1
