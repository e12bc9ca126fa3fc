"""What the format modules (ply.py, pcd.py) and clouds.py share: the fields that make up a
`Cloud`, what a reader hands over, how a reader says a file is bad, and the writers' check
that integers fit their type."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Fields that become part of `Cloud` rather than `CloudFile.columns`.
XYZ = ("x", "y", "z")
PLY_COLOR = ("red", "green", "blue")
PACKED_COLOR = ("rgb", "rgba")
RESERVED = frozenset(XYZ + PLY_COLOR + PACKED_COLOR + ("alpha", "label", "index"))


@dataclass
class Fields:
    """What a format reader hands to clouds.py, which makes the `Cloud` of it.

    names   : field names as in the file header
    arrays  : name -> (N,) array for every scalar per-point field
    format  : e.g. "pcd binary_compressed"
    grid    : (width, height) from the header, or None
    exact   : True if width * height must equal N (PCD); False if an `index` column may
              place fewer rows on a larger grid (our PLY obj_info convention)
    """

    names: tuple[str, ...]
    arrays: dict[str, np.ndarray]
    format: str
    grid: tuple[int, int] | None
    exact: bool
    comments: tuple[str, ...] = ()


class BadFile(Exception):
    """A problem with the file, described without the path (added by `read_cloud`)."""


def fitting(values: np.ndarray, n: int, dtype: type, what: str) -> np.ndarray:
    """(N,) integers checked to fit `dtype`, else ValueError."""
    values = np.asarray(values)
    if values.shape != (n,):
        raise ValueError(f"{what} must have shape ({n},), got {values.shape}")
    info = np.iinfo(dtype)
    if n and (values.min() < info.min or values.max() > info.max):
        raise ValueError(f"{what} do not fit {np.dtype(dtype).name}")
    return values
