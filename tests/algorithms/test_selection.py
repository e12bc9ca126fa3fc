"""The selection score (algorithms/selection.py): its terms, its preference among equals, and
its agreement with the quality metrics the grasps JSON shows."""

from pathlib import Path

import numpy as np
import pytest

from topgrasp.algorithms import selection as S

ROOT = Path(__file__).resolve().parents[2]


def circle(n=400, r=0.03):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rng = np.random.default_rng(0)
    rad = r * np.sqrt(rng.uniform(0, 1, n))
    return np.column_stack([rad * np.cos(t * 37), rad * np.sin(t * 37)])


def test_symmetry_is_1_for_round_and_square_tops_and_0_for_long_ones():
    assert S.symmetry(circle()) == pytest.approx(1.0)
    grid = np.stack(np.meshgrid(np.linspace(0, 0.06, 30), np.linspace(0, 0.06, 30)), -1)
    assert S.symmetry(grid.reshape(-1, 2)) == pytest.approx(1.0)
    long = grid.reshape(-1, 2) * [1.0, 0.4]
    assert S.symmetry(long) == 0.0
    mid = grid.reshape(-1, 2) * [1.0, 0.8]  # spread ratio 0.8: half way
    assert S.symmetry(mid) == pytest.approx(0.5, abs=0.01)
    assert S.symmetry(np.zeros((2, 2))) == 0.0


def diameters(angles, r=0.03):
    u = np.column_stack([np.cos(angles), np.sin(angles)])
    return np.stack([-r * u, r * u], axis=1)


def test_a_round_top_is_grasped_along_its_reference_direction_whatever_the_noise():
    # 36 diameters whose closure margins differ by noise (up to 4 degrees): the one nearest
    # the reference direction wins every time
    angles = np.radians(np.arange(0, 180, 5) + 1.0)
    contacts = diameters(angles)
    reference = np.array([np.cos(np.radians(62)), np.sin(np.radians(62))])
    rng = np.random.default_rng(3)
    for _ in range(20):
        margins = np.arctan(0.5) - np.radians(rng.uniform(0, 4, len(angles)))
        scores = S.grasp_scores(
            margins, 0.5, contacts, np.zeros(2), 0.03, 0.085, reference2d=reference, symmetry=1.0
        )
        assert np.degrees(angles[np.argmax(scores)]) == pytest.approx(61.0)
        assert ((scores >= 0) & (scores <= 1)).all()
    # without the preference, the noise decides
    plain = S.grasp_scores(margins, 0.5, contacts, np.zeros(2), 0.03, 0.085)
    assert np.degrees(angles[np.argmax(plain)]) != pytest.approx(61.0)


def test_of_two_rim_pinches_the_one_facing_the_reference_wins():
    reference = np.array([0.0, 1.0])
    near = np.array([[[0.0, 0.035], [0.0, 0.04]]])  # on the reference's side of the rim
    far = -near[:, ::-1]
    contacts = np.concatenate([far, near])
    margins = np.array([np.arctan(0.5), np.arctan(0.5) - np.radians(3)])
    scores = S.grasp_scores(
        margins, 0.5, contacts, np.zeros(2), 0.05, 0.085, reference2d=reference, symmetry=1.0
    )
    assert scores[1] > scores[0]


def test_an_elongated_top_still_ranks_by_quality():
    # a 10 x 4 cm box: across its narrow side beats along the reference across its long one
    contacts = np.array([[[0.0, -0.02], [0.0, 0.02]], [[-0.05, 0.0], [0.05, 0.0]]])
    margins = np.full(2, np.arctan(0.5))
    scores = S.grasp_scores(
        margins,
        0.5,
        contacts,
        np.zeros(2),
        0.054,
        0.12,
        reference2d=np.array([1.0, 0.0]),
        symmetry=0.0,
    )
    assert scores[0] > scores[1]
    # and a grasp 5 degrees off its sides loses to the square one, preference or not
    skew = np.radians(5)
    off = np.array(
        [[[-0.02 * np.sin(skew), -0.02 * np.cos(skew)], [0.02 * np.sin(skew), 0.02 * np.cos(skew)]]]
    )
    towards = np.array([np.sin(skew), np.cos(skew)])
    two = S.grasp_scores(
        np.array([np.arctan(0.5), np.arctan(0.5) - skew]),
        0.5,
        np.concatenate([contacts[:1], off]),
        np.zeros(2),
        0.054,
        0.085,
        reference2d=towards,
        symmetry=0.0,
    )
    assert two[0] > two[1]


def test_the_score_is_the_one_the_shown_closure_margin_gives():
    # issue 11: a rim pinch scored 0.98 while its closure_margin_deg was 0.4
    from topgrasp.algorithms.grasps import reference_direction, scorer, table_middle
    from topgrasp.config import resolve
    from topgrasp.pipeline import detect

    cfg = resolve()
    scene = detect(ROOT / "data" / "samples" / "clutter.ply", cfg)
    middle = table_middle(scene.cloud.points, scene.table)
    checked = 0
    for obj in scene.objects:
        reference = reference_direction(scene.table.normal, obj.top, middle) if obj.top else None
        for g in obj.grasps:
            margin = np.radians(g.metrics["closure_margin_deg"])
            again = scorer(obj.top, cfg.gripper, reference)(
                g.contacts2d[None], g.normals2d[None], margins=np.array([margin])
            )[0]
            # times how well the object's best grasp holds (its opening, its depth)
            best = obj.grasps[0]
            again *= S.hold(
                np.array([best.width]),
                np.array([best.opening]),
                np.array([best.depth]),
                cfg["grasp"].depth,
                cfg.gripper.max_opening,
            )[0]
            assert again == pytest.approx(g.score, abs=1e-6), (obj.id, g.method)
            checked += 1
    assert checked >= 20
