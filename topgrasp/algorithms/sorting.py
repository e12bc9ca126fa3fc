"""Stable orders of integer keys, by numpy's radix sort.

numpy's stable argsort is a radix sort for integers of 16 bits or fewer and a timsort for
wider ones: on the 278,000 voxel keys of a 640x480 scan (int64) 5.9 ms, where two radix
passes over 16 bits each take 4.5 ms (on the 130,000 table cells' x, one pass: 3 -> 0.7 ms).
A stable sort has one result, so the order is the same.
"""

from __future__ import annotations

import numpy as np


def stable_argsort(keys: np.ndarray) -> np.ndarray:
    """np.argsort(keys, kind="stable") of (N,) integers."""
    if len(keys) == 0:
        return np.argsort(keys, kind="stable")
    low = keys.min()
    span = int(keys.max()) - int(low)
    if span >= 1 << 32:
        return np.argsort(keys, kind="stable")
    shifted = keys.astype(np.int64, copy=False) - int(low)
    # least significant 16 bits first, then the rest, each pass stable
    order = np.argsort((shifted & 0xFFFF).astype(np.uint16), kind="stable")
    if span >= 1 << 16:
        high = (shifted >> 16).astype(np.uint16)
        order = order[np.argsort(high[order], kind="stable")]
    return order


def first_rows(keys: np.ndarray) -> np.ndarray:
    """The row of each distinct key's first occurrence, in key order (as np.unique's
    return_index): (N,) integers."""
    order = stable_argsort(keys)
    ordered = keys[order]
    first = np.ones(len(keys), bool)
    np.not_equal(ordered[1:], ordered[:-1], out=first[1:])
    return order[first]
