"""graspnetAPI's grasp array (io/graspnet.py): one row of 17 per grasp, in GraspGroup's order."""

from __future__ import annotations

import copy

import numpy as np

from topgrasp.io.graspnet import COLUMNS, graspnet_array


def test_one_row_per_grasp_in_graspnets_column_order(antipodal):
    _, config, doc = antipodal
    array = graspnet_array(doc)
    pairs = [(o, g) for o in doc["objects"] for g in o["grasps"]]
    assert array.shape == (len(pairs), COLUMNS) == (len(pairs), 17)
    assert array.dtype == np.float64
    for row, (obj, g) in zip(array, pairs):
        pose = np.array(g["pose"])
        np.testing.assert_allclose(
            row[:4], [g["score"], g["width"], config["gripper"]["finger_thickness"], g["depth"]]
        )
        np.testing.assert_allclose(row[4:13].reshape(3, 3), pose[:3, :3])
        np.testing.assert_allclose(row[13:16], pose[:3, 3])
        assert row[16] == obj["id"]
        rotation = row[4:13].reshape(3, 3)
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
        # graspnetAPI's x is the approach, y the closing axis
        np.testing.assert_allclose(rotation[:, 0], g["approach"], atol=1e-9)
        np.testing.assert_allclose(rotation[:, 1], g["closing"], atol=1e-9)


def test_a_document_without_grasps_is_an_empty_array(antipodal):
    doc = copy.deepcopy(antipodal[2])
    for obj in doc["objects"]:
        obj["grasps"] = []
    assert graspnet_array(doc).shape == (0, COLUMNS)
