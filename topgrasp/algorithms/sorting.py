"""Stable orders of integer keys, by one sort of the keys tagged with their rows.

numpy's stable argsort is a radix sort for integers of 16 bits or fewer and a timsort for
wider ones (on the 278,000 voxel keys of a 640x480 scan, int64: 5.9 ms). Each key shifted
up and its row put in the low bits makes every value distinct, ordered by key and then by
row, so a plain `np.sort` of these (numpy's SIMD sort: 2.4 ms) is the stable order, and
the rows are its low bits (stable_argsort 6.4 -> 2.6 ms, first_rows 8.4 -> 4.9 ms). Keys
within 16 bits of each other take the radix sort. A stable sort has one result, so the
order is the same.
"""

from __future__ import annotations

import numpy as np


def _tagged(keys: np.ndarray) -> tuple[np.ndarray, int] | None:
    """(N,) keys - min << bits | row, sorted, and bits; None when they do not fit an int64."""
    n = len(keys)
    low = int(keys.min())
    bits = max(n - 1, 1).bit_length()
    if int(keys.max()) - low >= 1 << (63 - bits):
        return None
    tagged = keys.astype(np.int64) - low  # a copy: the caller's keys stay
    tagged <<= bits
    tagged |= np.arange(n)
    tagged.sort()
    return tagged, bits


def stable_argsort(keys: np.ndarray) -> np.ndarray:
    """np.argsort(keys, kind="stable") of (N,) integers."""
    if len(keys) and int(keys.max()) - int(keys.min()) < 1 << 16:
        # one pass of numpy's radix sort is faster still (130,000 table cells' x: 0.6 ms)
        return np.argsort((keys - keys.min()).astype(np.uint16), kind="stable")
    tagged = _tagged(keys) if len(keys) else None
    if tagged is None:
        return np.argsort(keys, kind="stable")
    order, bits = tagged
    order &= (1 << bits) - 1
    return order


def first_rows(keys: np.ndarray) -> np.ndarray:
    """The row of each distinct key's first occurrence, in key order (as np.unique's
    return_index): (N,) integers."""
    tagged = _tagged(keys) if len(keys) else None
    if tagged is None:
        return np.unique(keys, return_index=True)[1]
    order, bits = tagged
    key = order >> bits
    first = np.ones(len(keys), bool)
    np.not_equal(key[1:], key[:-1], out=first[1:])
    order = order[first]
    order &= (1 << bits) - 1
    return order


def key_runs(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(order, starts): the stable order of (N,) integer keys, and where each distinct key's
    run of rows starts in it, in key order (`order[starts]` is np.unique's return_index);
    per-key reductions over `order` (np.minimum.reduceat, ...) then take no np.unique
    inverse and no ufunc.at, 3-4 times slower."""
    order = stable_argsort(keys)
    ordered = keys[order]
    first = np.ones(len(keys), bool)
    np.not_equal(ordered[1:], ordered[:-1], out=first[1:])
    return order, np.flatnonzero(first)
