"""Per-object work on every core, where it pays.

The hull stage's time is almost all Qhull (the Delaunay triangulations of the top
surfaces), which releases the GIL, so a thread pool spreads its objects over the cores (on
clutter_s1 with two: 38 -> 29 ms, median of 21). The other per-object stages are mostly
Python and numpy on small arrays: threads made them slower, so they stay serial (quality
too, since its wrench hulls are built without Qhull's pre-merging: 27 ms serial, 29 on two
threads).
`map` keeps the objects' order, so results are identical to a serial loop.

Processes running scans side by side (`topgrasp eval --workers N`) each get their share of the
cores for the pool (`share_cores`): N processes each running a pool as wide as the machine
fight over it (two workers on two cores: 11.8 s of pipeline time instead of 5.1 s over the
mOSD learn set).

BLAS runs on one thread while stages run (`one_blas_thread`). Our products are thin (N x 3
points against a few normals): memory-bound, so a second thread gains nothing when idle and
costs a lot when another process holds the cores (RANSAC's scoring, 4096 points x 1000
planes: 27 ms on two threads beside a busy process, 7 ms on one).

The memory numpy frees stays with the process for the next arrays (`keep_freed_memory`).
glibc hands large freed blocks back to the system (above 128 KiB, or the largest block
freed so far), and the next array's pages are then faulted in afresh: on a virtual machine
a fresh page costs microseconds, so touching a new 1 MB temporary took 0.6 ms, 20 times the
arithmetic on it (concatenating the 135,000 neighbour indices of the crease search: 1.4 ms,
0.17 ms in memory already held). A scan makes hundreds of such temporaries.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

T = TypeVar("T")
R = TypeVar("R")

_POOL: ThreadPoolExecutor | None = None
_THREADS = os.cpu_count() or 1
_BLAS = None  # threadpoolctl's controller: finding the BLAS libraries once takes 1.3 ms


def share_cores(processes: int) -> None:
    """Use this process's share of the cores for the object pool when `processes` run at once."""
    global _THREADS
    _THREADS = max(1, (os.cpu_count() or 1) // processes)


def one_blas_thread():
    """A context in which numpy's and scipy's BLAS use one thread (threadpoolctl)."""
    global _BLAS
    if _BLAS is None:
        import scipy.linalg  # noqa: F401 - loads scipy's BLAS, so that it is limited too
        from threadpoolctl import ThreadpoolController

        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


_KEPT = False
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters


def keep_freed_memory() -> None:
    """Have glibc keep freed memory for reuse, once per process: blocks below 32 MiB come
    from its heap, which it no longer trims. Nothing where the C library is not glibc."""
    global _KEPT
    if _KEPT:
        return
    _KEPT = True
    try:
        libc = os.confstr("CS_GNU_LIBC_VERSION") or ""
    except (AttributeError, ValueError, OSError):  # not a glibc system
        return
    if not libc.startswith("glibc"):
        return
    import ctypes

    mallopt = ctypes.CDLL(None).mallopt
    # 32 MiB: the largest threshold every 64-bit glibc accepts; one refused stays adaptive
    if mallopt(M_MMAP_THRESHOLD, 32 << 20):
        mallopt(M_TRIM_THRESHOLD, 1 << 30)


def map_objects(fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
    """[fn(item) for item in items], computed on a shared pool of threads."""
    global _POOL
    items = list(items)
    if len(items) < 2 or _THREADS < 2:
        return [fn(item) for item in items]
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=_THREADS, thread_name_prefix="topgrasp")
    return list(_POOL.map(fn, items))


def scan_processes(workers: int):
    """A pool of `workers` processes for scans side by side, each with its share of the
    cores (`share_cores`). Spawned, not forked: a forked child inherits the locks of the
    parent's threads (the hull stage's pool) in whatever state they were, and can hang on
    them."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=share_cores,
        initargs=(workers,),
    )
