"""A cloud given on standard input (`topgrasp detect -`): spooled to a file, because the
readers (Open3D, plyfile, pypcd4) read files, under the suffix its header says."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import BinaryIO

from topgrasp.errors import InputError

STDIN = "-"  # how the command line and the results name standard input


def sniff_suffix(head: bytes) -> str | None:
    """'.ply' or '.pcd' from the first bytes of a file, or None for neither. A PLY file
    starts with the line 'ply'; a PCD file with its '# .PCD' comment or its first header
    keys (the comment is optional)."""
    if head.startswith(b"ply") and head[3:4] in (b"\n", b"\r"):
        return ".ply"
    first = head.lstrip().split(b"\n", 1)[0].strip().upper()
    if first.startswith(b"# .PCD") or first.split(b" ", 1)[0] in (b"VERSION", b"FIELDS"):
        return ".pcd"
    return None


def spool(stream: BinaryIO, folder: str | Path) -> Path:
    """Copy `stream` into `folder` as stdin.ply or stdin.pcd; an InputError (named '-')
    when it is empty or neither."""
    head = stream.read(64)
    suffix = sniff_suffix(head)
    if suffix is None:
        what = "is empty" if not head else "is neither a PLY nor a PCD file (by its header)"
        raise InputError(f"{STDIN}: standard input {what}")
    path = Path(folder) / f"stdin{suffix}"
    with open(path, "wb") as f:
        f.write(head)
        shutil.copyfileobj(stream, f)
    return path
