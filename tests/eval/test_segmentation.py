"""Known answers for the segmentation scores (topgrasp.eval.segmentation)."""

from __future__ import annotations

import numpy as np
import pytest

from topgrasp.errors import ConfigError, InputError
from topgrasp.eval.segmentation import (
    boundary_map,
    boundary_radius,
    boundary_scores,
    dataset_scores,
    gt_objects,
    segmentation_scores,
    table_iou,
)
from topgrasp.io.original_points import on_original_points
from topgrasp.model import Cloud, ObjectCluster, Plane, Scene, Source


def labels(*runs):
    """A label map from (label, count) runs."""
    return np.concatenate([np.full(count, label, np.int64) for label, count in runs])


# --------------------------------------------------------------------------- per scene


def test_perfect_segmentation_any_ids_and_order():
    gt = labels((0, 5), (21, 10), (0, 3), (34, 7), (35, 4))
    pred = labels((0, 5), (3, 10), (0, 3), (1, 7), (2, 4))
    s = segmentation_scores(gt, pred)
    assert s["precision"] == s["recall"] == s["f_measure"] == s["share_f75"] == 1.0
    assert (s["n_gt"], s["n_pred"]) == (3, 3)
    assert (s["over_segmented"], s["under_segmented"]) == (0, 0)
    assert s["matched"] == [(21, 3, 1.0), (34, 1, 1.0), (35, 2, 1.0)]


def test_merge_of_two_equal_objects():
    # A (10) and B (10) predicted as one object of 20: F[A]=F[B]=2*10/30; one pair matched,
    # 10 of the 20 predicted points count: P = R = F = 0.5, no pair above 0.75.
    gt = labels((0, 4), (20, 10), (30, 10))
    pred = labels((0, 4), (1, 20))
    s = segmentation_scores(gt, pred)
    assert s["precision"] == pytest.approx(0.5)
    assert s["recall"] == pytest.approx(0.5)
    assert s["f_measure"] == pytest.approx(0.5)
    assert s["share_f75"] == 0.0
    assert len(s["matched"]) == 1 and s["matched"][0][2] == pytest.approx(2 / 3)
    assert (s["under_segmented"], s["over_segmented"]) == (1, 0)


def test_merge_of_unequal_objects_matches_the_larger():
    # A (30) + B (10) -> one prediction of 40: F[A] = 60/70 > 0.75 matched, F[B] = 20/50.
    gt = labels((20, 30), (30, 10))
    pred = labels((1, 40))
    s = segmentation_scores(gt, pred)
    assert s["matched"] == [(20, 1, pytest.approx(60 / 70))]
    assert s["precision"] == pytest.approx(0.75)
    assert s["recall"] == pytest.approx(0.75)
    assert s["f_measure"] == pytest.approx(0.75)
    assert s["f_measure"] < 1
    assert s["share_f75"] == pytest.approx(0.5)
    assert s["under_segmented"] == 1


def test_merge_of_three_counts_two():
    s = segmentation_scores(labels((20, 5), (30, 5), (40, 5)), labels((7, 15)))
    assert s["under_segmented"] == 2 and s["over_segmented"] == 0


def test_split_in_two():
    # A (20) split 12 / 8: F = 24/32 = 0.75 (not > 0.75) and 16/28; P = R = F = 12/20.
    gt = labels((0, 3), (20, 20))
    pred = labels((0, 3), (1, 12), (2, 8))
    s = segmentation_scores(gt, pred)
    assert s["matched"] == [(20, 1, 0.75)]
    assert s["precision"] == pytest.approx(0.6)
    assert s["recall"] == pytest.approx(0.6)
    assert s["f_measure"] == pytest.approx(0.6)
    assert s["share_f75"] == 0.0
    assert (s["over_segmented"], s["under_segmented"]) == (1, 0)


def test_split_in_three_and_background_spill():
    # a piece mostly on the background is not "inside" the object
    gt = labels((20, 30), (0, 10))
    pred = labels((1, 10), (2, 10), (3, 8), (4, 12))  # piece 4: 2 points in, 10 outside
    s = segmentation_scores(gt, pred)
    assert s["over_segmented"] == 2


def test_precision_counts_false_positive_objects():
    gt = labels((20, 10), (0, 10))
    pred = labels((1, 10), (2, 10))
    s = segmentation_scores(gt, pred)
    assert s["recall"] == 1.0 and s["precision"] == pytest.approx(0.5)
    assert s["f_measure"] == pytest.approx(2 / 3)
    assert s["share_f75"] == 1.0
    assert s["matched"] == [(20, 1, 1.0)]


def test_edge_no_prediction():
    s = segmentation_scores(labels((20, 5), (0, 5)), np.zeros(10, np.int64))
    assert (s["precision"], s["recall"], s["f_measure"], s["share_f75"]) == (1, 0, 0, 0)
    assert (s["n_gt"], s["n_pred"], s["matched"]) == (1, 0, [])


def test_edge_no_ground_truth():
    s = segmentation_scores(np.zeros(10, np.int64), labels((1, 5), (0, 5)))
    assert (s["precision"], s["recall"], s["f_measure"]) == (0, 1, 0)
    assert (s["n_gt"], s["n_pred"]) == (0, 1)


def test_edge_both_empty():
    s = segmentation_scores(np.zeros(4, np.int64), np.zeros(4, np.int64))
    assert (s["precision"], s["recall"], s["f_measure"], s["share_f75"]) == (1, 1, 1, 1)
    assert (s["over_segmented"], s["under_segmented"]) == (0, 0)


def test_length_mismatch_raises():
    with pytest.raises(ValueError):
        segmentation_scores(np.zeros(3), np.zeros(4))


def test_gt_objects_mosd_convention():
    raw = np.array([0, 1, 5, 9, 10, 19, 20, 21, 29, 30, 45])
    assert gt_objects(raw).tolist() == [0, 0, 0, 0, 0, 0, 20, 21, 29, 30, 45]
    assert gt_objects(raw).dtype == np.int64
    # disjoint parts of one object (21, 22) are separate GT objects
    s = segmentation_scores(gt_objects(np.array([1, 21, 21, 22, 22])), np.array([0, 1, 1, 2, 2]))
    assert s["n_gt"] == 2 and s["f_measure"] == 1.0


def test_table_iou():
    a = np.array([1, 1, 1, 0, 0], bool)
    b = np.array([0, 1, 1, 1, 0], bool)
    assert table_iou(a, b) == pytest.approx(2 / 4)
    assert table_iou(a, a) == 1.0
    assert table_iou(np.zeros(3, bool), np.zeros(3, bool)) == 1.0
    assert table_iou(a, np.zeros(5, bool)) == 0.0


# --------------------------------------------------------------------------- mapping back


def tiny_scene():
    """10 original points; rows 1, 3, 5, 7 kept; objects on rows (1, 3) and (7); table on 5."""
    nan = np.nan
    original = np.array(
        [
            [nan, nan, nan],  # 0 invalid
            [0.00, 0.0, 1.0],  # 1 kept, object 0
            [0.001, 0.0, 1.0],  # 2 dropped, 1 mm from 1        -> object 0
            [0.10, 0.0, 1.0],  # 3 kept, object 0
            [0.105, 0.0, 1.0],  # 4 dropped, 5 mm from 3        -> too far
            [0.20, 0.0, 1.0],  # 5 kept, table, no object
            [0.201, 0.0, 1.0],  # 6 dropped, 1 mm from 5 (2.5 mm from 7) -> background/table
            [0.2035, 0.0, 1.0],  # 7 kept, object 1
            [0.2045, 0.0, 1.0],  # 8 dropped, 1 mm from 7        -> object 1
            [nan, nan, nan],  # 9 invalid
        ]
    )
    kept = np.array([1, 3, 5, 7])
    plane = Plane(
        normal=np.array([0.0, 0.0, 1.0]), offset=-1.0, frame=np.eye(4), inliers=np.array([2])
    )
    scene = Scene(
        source=Source(path="x"),
        cloud=Cloud(original[kept], kept),
        table=plane,
        objects=(
            ObjectCluster(id=0, index=np.array([0, 1])),
            ObjectCluster(id=1, index=np.array([3])),
        ),
    )
    return original, scene


def test_predicted_labels_maps_through_cloud_index():
    original, scene = tiny_scene()
    expected = [0, 1, 0, 1, 0, 0, 0, 2, 0, 0]
    out = on_original_points(original, scene)[0]
    assert out.dtype == np.int64 and out.tolist() == expected
    assert on_original_points(10, scene)[0].tolist() == expected


def test_predicted_labels_fills_voxel_dropped_points_within_voxel_only():
    original, scene = tiny_scene()
    out = on_original_points(original, scene, voxel=0.003)[0]
    assert out.tolist() == [0, 1, 1, 1, 0, 0, 0, 2, 2, 0]
    # a larger voxel reaches point 4 too
    assert on_original_points(original, scene, voxel=0.006)[0].tolist()[4] == 1


def test_predicted_labels_fill_needs_points():
    _, scene = tiny_scene()
    with pytest.raises(ValueError):
        on_original_points(10, scene, voxel=0.003)[0]


def test_a_scene_of_other_points_or_a_bad_voxel_is_the_projects_error():
    original, scene = tiny_scene()
    with pytest.raises(InputError, match="not made from them"):
        on_original_points(original[:5], scene)
    with pytest.raises(ConfigError, match="voxel"):
        on_original_points(original, scene, voxel=0.0)


def test_table_mask_maps_and_fills():
    original, scene = tiny_scene()
    assert np.flatnonzero(on_original_points(original, scene)[1]).tolist() == [5]
    assert np.flatnonzero(on_original_points(original, scene, voxel=0.003)[1]).tolist() == [5, 6]


def test_scene_without_results_is_all_background():
    original, scene = tiny_scene()
    bare = Scene(source=Source(path="x"), cloud=scene.cloud)
    assert not on_original_points(original, bare, voxel=0.003)[0].any()
    assert not on_original_points(original, bare)[1].any()
    assert not on_original_points(original, Scene(source=Source(path="x")))[0].any()


def test_end_to_end_on_tiny_scene():
    original, scene = tiny_scene()
    gt = gt_objects(np.array([0, 21, 21, 21, 21, 1, 1, 31, 31, 0]))
    s = segmentation_scores(gt, on_original_points(original, scene, voxel=0.003)[0])
    # object 21 (4 points): 3 predicted; object 31: both -> P = 5/5, R = 5/6
    assert s["precision"] == 1.0 and s["recall"] == pytest.approx(5 / 6)
    raw = np.array([0, 21, 21, 21, 21, 1, 1, 31, 31, 0])
    gt_table = (raw >= 1) & (raw <= 9)
    assert table_iou(gt_table, on_original_points(original, scene)[1]) == pytest.approx(0.5)
    assert table_iou(gt_table, on_original_points(original, scene, voxel=0.003)[1]) == 1.0


# --------------------------------------------------------------------------- data set


def test_dataset_scores_means_f_not_recomputed_and_per_category():
    rows = [
        {
            "name": "a",
            "category": "boxes",
            "precision": 1.0,
            "recall": 0.0,
            "f_measure": 0.0,
            "share_f75": 0.0,
            "n_gt": 2,
            "matched": [],
            "over_segmented": 1,
        },
        {
            "name": "b",
            "category": "boxes",
            "precision": 0.0,
            "recall": 1.0,
            "f_measure": 0.0,
            "share_f75": 0.5,
            "n_gt": 4,
            "matched": [(20, 1, 0.9)],
            "over_segmented": 0,
        },
        {
            "name": "c",
            "category": "cylinders",
            "precision": 0.5,
            "recall": 0.5,
            "f_measure": 0.5,
            "share_f75": 1.0,
            "n_gt": 3,
            "matched": [],
            "over_segmented": 3,
        },
    ]
    d = dataset_scores(rows)
    assert d["n_scenes"] == 3
    assert d["precision"] == pytest.approx(0.5) and d["recall"] == pytest.approx(0.5)
    assert d["f_measure"] == pytest.approx(0.5 / 3)  # not 2PR/(P+R) = 0.5
    assert d["share_f75"] == pytest.approx(0.5)
    assert d["n_gt"] == pytest.approx(3.0)
    assert d["over_segmented"] == pytest.approx(4 / 3)
    assert "matched" not in d and "name" not in d
    boxes = d["per_category"]["boxes"]
    assert boxes["n_scenes"] == 2
    assert boxes["precision"] == pytest.approx(0.5) and boxes["f_measure"] == 0.0
    assert boxes["share_f75"] == pytest.approx(0.25)
    assert d["per_category"]["cylinders"]["f_measure"] == pytest.approx(0.5)


def test_dataset_scores_from_real_rows_without_category():
    rows = [
        segmentation_scores(labels((20, 10)), labels((1, 10))),
        segmentation_scores(labels((20, 10)), np.zeros(10, np.int64)),
    ]
    d = dataset_scores(rows)
    assert d["f_measure"] == pytest.approx(0.5) and d["precision"] == 1.0
    assert d["recall"] == pytest.approx(0.5) and d["per_category"] == {}
    assert dataset_scores([]) == {"n_scenes": 0, "per_category": {}}


# --------------------------------------------------------------------------- boundaries


def square(shape=(40, 60), top=10, left=10, size=12, label=1, image=None):
    image = np.zeros(shape, np.int64) if image is None else image
    image[top : top + size, left : left + size] = label
    return image


def matched(gt, pred):
    return segmentation_scores(gt.ravel(), pred.ravel())["matched"]


def test_boundary_map_marks_the_pixels_before_a_change_right_or_down():
    mask = square(shape=(6, 6), top=2, left=2, size=2).astype(bool)
    expected = np.zeros((6, 6), bool)
    expected[1, 1:4] = expected[1:4, 1] = True  # before the square, above and left of it
    expected[2:4, 3] = expected[3, 2:4] = True  # its own last column and row
    assert (boundary_map(mask) == expected).all()
    assert not boundary_map(np.ones((4, 4), bool)).any()  # the image border is no boundary


def test_boundary_radius_is_three_pixels_at_vga():
    assert boundary_radius(480, 640) == 3 and boundary_radius(48, 64) == 1


def test_boundaries_within_the_radius_match_and_farther_ones_do_not():
    gt = square()
    perfect = boundary_scores(gt, gt, matched(gt, gt), radius=3)
    assert perfect == {"boundary_precision": 1.0, "boundary_recall": 1.0, "boundary_f_measure": 1.0}
    near = square(left=12)  # 2 px to the right: every boundary pixel within 3 px
    assert boundary_scores(gt, near, matched(gt, near), radius=3)["boundary_f_measure"] == 1.0
    far = square(left=16)  # 6 px: only the top and bottom rows' overlapping parts match
    s = boundary_scores(gt, far, matched(gt, far), radius=3)
    assert 0.3 < s["boundary_f_measure"] < 0.8
    assert s["boundary_precision"] == pytest.approx(s["boundary_recall"])  # same shape


def test_a_missed_object_costs_boundary_recall_only():
    gt = square(image=square(), left=35, label=2)
    pred = square()  # finds the first square only
    s = boundary_scores(gt, pred, matched(gt, pred), radius=3)
    assert s["boundary_precision"] == 1.0 and s["boundary_recall"] == pytest.approx(0.5)


def test_boundary_edge_cases_follow_the_overlap_scores():
    empty, gt = np.zeros((20, 20), np.int64), square(shape=(20, 20), top=2, left=2)
    assert boundary_scores(empty, empty, [])["boundary_f_measure"] == 1.0
    assert boundary_scores(gt, empty, [])["boundary_precision"] == 1.0
    assert boundary_scores(empty, gt, [])["boundary_recall"] == 1.0
    assert boundary_scores(gt, empty, [])["boundary_f_measure"] == 0.0
