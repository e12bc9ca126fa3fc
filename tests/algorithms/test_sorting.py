"""stable_argsort and first_rows give numpy's stable order and first occurrences."""

from __future__ import annotations

import numpy as np
import pytest

from topgrasp.algorithms.sorting import first_rows, key_runs, stable_argsort


@pytest.mark.parametrize(
    "low, high",
    [(0, 300), (-5000, 60000), (0, 1 << 30), (-(1 << 40), 1 << 40), (-(1 << 62), 1 << 62)],
)
def test_the_orders_and_first_rows_are_numpys(low, high):
    keys = np.random.default_rng(1).integers(low, high, 50_000)
    keys[::7] = keys[0]  # many ties: the order among them is the rows'
    assert np.array_equal(stable_argsort(keys), np.argsort(keys, kind="stable"))
    assert np.array_equal(first_rows(keys), np.unique(keys, return_index=True)[1])


def test_the_callers_keys_stay_and_empty_keys_have_no_rows():
    keys = np.array([3, 1, 3, 2])
    assert stable_argsort(keys).tolist() == [1, 3, 0, 2]
    assert first_rows(keys).tolist() == [1, 3, 0]
    assert keys.tolist() == [3, 1, 3, 2]
    assert len(stable_argsort(np.zeros(0, np.int64))) == len(first_rows(np.zeros(0, np.int64))) == 0


def test_key_runs_are_numpys_unique_rows_and_groups():
    keys = np.random.default_rng(2).integers(-40, 40, 5000)
    order, starts = key_runs(keys)
    unique, first, counts = np.unique(keys, return_index=True, return_counts=True)
    assert np.array_equal(order[starts], first)
    assert np.array_equal(keys[order[starts]], unique)
    assert np.array_equal(np.diff(np.r_[starts, len(keys)]), counts)
    assert np.array_equal(order, np.argsort(keys, kind="stable"))
