"""Per-object work on every core, where it pays.

The quality stage's time is almost all Qhull (the Ferrari-Canny wrench hulls), which
releases the GIL, so a thread pool spreads its objects over the cores (38 -> 27 ms on
clutter_s1 with two). The other per-object stages are mostly Python and numpy on small
arrays: threads made them slower, so they stay serial. `map` keeps the objects' order, so
results are identical to a serial loop.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Iterable, TypeVar

T = TypeVar("T")
R = TypeVar("R")

_POOL: ThreadPoolExecutor | None = None


def map_objects(fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
    """[fn(item) for item in items], computed on a shared pool of threads."""
    global _POOL
    items = list(items)
    if len(items) < 2 or (os.cpu_count() or 1) < 2:
        return [fn(item) for item in items]
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=os.cpu_count(), thread_name_prefix="topgrasp")
    return list(_POOL.map(fn, items))
