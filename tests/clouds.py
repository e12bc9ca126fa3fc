"""Small clouds and broken files the tests make (light to import: the corpus cases' make.py
files use them too, each in a process of its own)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from topgrasp.model import Cloud


def plane_cloud(n: int = 20000, z: float = 0.8, seed: int = 0) -> Cloud:
    """A bare table seen from above: a noisy horizontal plane, nothing on it."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.3, 0.3, (n, 2))
    points = np.c_[xy, z + 0.001 * rng.standard_normal(n)]
    return Cloud(points=points, index=np.arange(n))


def small_cloud(n: int = 1000, seed: int = 0) -> Cloud:
    return Cloud(points=np.random.default_rng(seed).random((n, 3)), index=np.arange(n))


def cut(path: Path, nbytes: int) -> Path:
    """The file without its last `nbytes` (a download cut short)."""
    data = path.read_bytes()
    path.write_bytes(data[:-nbytes])
    return path


def table_stage_file(path: Path, edit) -> Path:
    """The stage file `stage table` writes for a bare table (`plane_cloud`), its header
    document replaced by `edit(header)` (a stage file someone edited by hand)."""
    from topgrasp.config import resolve
    from topgrasp.io.clouds import write_cloud
    from topgrasp.io.scene_file import save_scene
    from topgrasp.model import Scene, Source
    from topgrasp.pipeline import Context, run_stages

    plane = path.with_name("plane.ply")
    write_cloud(plane, plane_cloud(4000))
    cfg = resolve()
    scene = run_stages(
        Scene(source=Source(path=str(plane))),
        ["load", "crop", "denoise", "downsample", "table"],
        Context(cfg),
    )
    save_scene(path, scene, cfg.as_dict())
    head, body = path.read_bytes().split(b"end_header\n", 1)
    marker = b"comment topgrasp-scene "
    before, rest = head.split(marker, 1)
    text, after = rest.split(b"\n", 1) if b"\n" in rest else (rest, b"")
    path.write_bytes(
        before + marker + edit(text.decode()).encode() + b"\n" + after + b"end_header\n" + body
    )
    return path
