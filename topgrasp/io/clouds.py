"""Read and write point cloud files: PLY (ply.py, via plyfile) and PCD (pcd.py, via pypcd4).

`read_cloud` turns a file into a `Cloud` (points in file order, NaN rows kept) plus the
file's other per-point fields and header comments. Everything that can go wrong with a
user's file becomes an `InputError` whose message is one line starting with the path.

`write_cloud` writes binary little-endian PLY that `read_cloud` restores exactly (points
bit for bit, index, colours, labels, grid, extra columns, comments); `write_pcd` writes PCD
for other tools. Both write atomically.

Conventions shared by both formats:
- a per-point `index` field, if present, becomes `Cloud.index` (else `arange(N)`);
- a `label` field becomes `Cloud.labels` (int64; non-finite float labels become -1);
- colours come from `rgb` / `rgba` (packed 0x00RRGGBB / 0xAARRGGBB) or `red green blue`;
- PLY has no grid, so `write_cloud` stores it as `obj_info width W` / `obj_info height H`.
  A grid larger than the vertex count is allowed when an `index` column says which grid
  cell each row is (a cropped organized cloud).
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from topgrasp.algorithms.columns import finite_rows
from topgrasp.errors import InputError
from topgrasp.io.cloud_format import PACKED_COLOR, PLY_COLOR, RESERVED, XYZ, BadFile, Fields
from topgrasp.io.limits import MAX_COORDINATE
from topgrasp.io.pcd import read_pcd, write_pcd
from topgrasp.io.ply import read_ply, write_ply as write_cloud
from topgrasp.model import Cloud, Source

__all__ = ["SUPPORTED_EXTENSIONS", "CloudFile", "read_cloud", "write_cloud", "write_pcd"]

SUPPORTED_EXTENSIONS = (".ply", ".pcd")


@dataclass(frozen=True, eq=False)
class CloudFile:
    """A point cloud file as read.

    cloud   : the points, index, colours, labels and grid
    source  : path, sha256, format and header summary
    columns : name -> (N,) array, every other scalar per-point field (e.g. "intensity"),
              in file order, native byte order; PCD fields with COUNT k > 1 appear as
              k columns "name__0000" ... (pypcd4's naming). Names that write_cloud
              reserves (x y z red green blue alpha rgb rgba label index) never appear,
              so `write_cloud(path, cf.cloud, cf.columns, cf.comments)` always works.
    comments: the PLY header's comment lines without "comment "; () for PCD
    """

    cloud: Cloud
    source: Source
    columns: dict[str, np.ndarray]
    comments: tuple[str, ...]


def read_cloud(path: str | Path, allow_empty: bool = False) -> CloudFile:
    """Read a .ply or .pcd file (extension case-insensitive).

    Returns a CloudFile whose cloud has points (N, 3) float64 in file order, NaN rows
    kept, index (N,) int64, colors (N, 3) uint8 or None, labels (N,) int64 or None.
    Raises InputError (one line, starting with the path) for any unusable file, including
    one without points unless `allow_empty` (a stage file of a scene whose crop kept none).
    """
    name = str(path)
    p = Path(path)
    try:
        try:
            size = p.stat().st_size
        except FileNotFoundError:
            raise BadFile("no such file") from None
        except OSError as e:
            raise BadFile(f"cannot read: {e.strerror}") from None
        if p.is_dir():
            raise BadFile("is a directory, not a point cloud file")
        ext = p.suffix.lower()
        if ext not in SUPPORTED_EXTENSIONS:
            what = f"unsupported extension '{p.suffix}'" if p.suffix else "no file extension"
            raise BadFile(f"{what} (supported: {', '.join(SUPPORTED_EXTENSIONS)})")
        if size == 0:
            raise BadFile("empty file (0 bytes)")
        try:
            sha = _sha256(p)
            with _quiet():
                fields = read_pcd(p) if ext == ".pcd" else read_ply(p)
                return _assemble(name, sha, fields, allow_empty)
        except OSError as e:
            raise BadFile(f"cannot read: {e.strerror}") from None
    except BadFile as e:
        # Library messages may span lines; the CLI prints one.
        raise InputError(f"{name}: {' '.join(str(e).split())}") from None


def _sha256(path: Path) -> str:
    # hashlib.file_digest is Python 3.11's; topgrasp runs on 3.10
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            digest.update(chunk)
    return digest.hexdigest()


@contextmanager
def _quiet() -> Iterator[None]:
    """Keep library and numpy warnings (e.g. loadtxt "no data", NaN casts) off stderr."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        yield


def _assemble(name: str, sha: str, f: Fields, allow_empty: bool) -> CloudFile:
    """Build the CloudFile from the fields a format reader found, checking them."""
    missing = [c for c in XYZ if c not in f.arrays]
    if missing:
        raise BadFile(
            f"missing field(s) {' '.join(missing)} (fields: {' '.join(f.names) or 'none'})"
        )
    n = len(f.arrays["x"])
    if n == 0 and not allow_empty:
        raise BadFile("no points (the header declares 0)")

    points = np.empty((n, 3), dtype=np.float64)
    for j, c in enumerate(XYZ):
        points[:, j] = f.arrays[c]
    used = set(XYZ)

    index = np.arange(n, dtype=np.int64)
    if "index" in f.arrays:
        index = _to_index(f.arrays["index"])
        used.add("index")

    colors = None
    packed = next(
        (
            c
            for c in PACKED_COLOR
            if c in f.arrays and (f.arrays[c].itemsize == 4 or f.arrays[c].dtype == np.float64)
        ),
        None,
    )
    if packed is not None:
        colors = _unpack_rgb(f.arrays[packed])
        used.add(packed)
    elif all(c in f.arrays for c in PLY_COLOR):
        colors = np.stack([_to_uint8(f.arrays[c]) for c in PLY_COLOR], axis=1)
        used.update(PLY_COLOR + ("alpha",))

    labels = None
    if "label" in f.arrays:
        labels = _to_int64(f.arrays["label"], fill=-1)
        used.add("label")

    width, height = f.grid if f.grid is not None else (n, 1)
    if width * height > max(n, MAX_GRID_CELLS):
        # results and pictures spread the rows over the grid (Cloud.filled): 43 bytes a cell
        raise BadFile(
            f"grid {width}x{height} of {width * height} cells for {n} points; topgrasp "
            f"reads grids of at most {MAX_GRID_CELLS} cells beyond the points"
        )
    if width * height != n and n > 0:
        if f.exact:
            raise BadFile(f"WIDTH*HEIGHT = {width}*{height} = {width * height} but POINTS = {n}")
        if "index" not in f.arrays or n > width * height or index.max() >= width * height:
            raise BadFile(
                f"obj_info grid {width}x{height} = {width * height} points does not fit "
                f"the {n} vertices (needs as many vertices, or an index column "
                f"within it)"
            )

    if n > 0 and not _any_finite_row(points):
        raise BadFile(f"no finite points (all {n} have NaN or infinite coordinates)")
    largest = _largest_coordinate(points)
    if largest > MAX_COORDINATE:
        raise BadFile(
            f"a coordinate of {largest:.3g}; topgrasp reads coordinates within "
            f"+-{MAX_COORDINATE:.0e} (a scene in metres or millimetres)"
        )

    columns = {
        k: np.array(v, dtype=v.dtype.newbyteorder("="))
        for k, v in f.arrays.items()
        if k not in used and k not in RESERVED
    }
    cloud = Cloud(
        points=points,
        index=index,
        colors=colors,
        labels=labels,
        width=int(width),
        height=int(height),
    )
    source = Source(
        path=name,
        sha256=sha,
        format=f.format,
        n_points=n,
        width=int(width),
        height=int(height),
        fields=f.names,
    )
    return CloudFile(cloud=cloud, source=source, columns=columns, comments=f.comments)


#: The most grid cells beyond the rows a file may declare (PLY obj_info with an `index`
#: column: a cropped organized scan): 4096 x 4096.
MAX_GRID_CELLS = 2**24


def _largest_coordinate(points: np.ndarray) -> float:
    """The largest magnitude of a finite coordinate of (N, 3) points (0 when there is none)."""
    return max((_largest_finite(c) for c in points.T), default=0.0)


def _largest_finite(values: np.ndarray) -> float:
    # a column's min and max are the answer unless it holds a NaN or an infinity, and
    # take a fifth of the time of the masked reduction over its magnitudes
    largest = max(float(values.max(initial=0.0)), -float(values.min(initial=0.0)))
    if np.isfinite(largest):
        return largest
    return float(np.max(np.abs(values), initial=0.0, where=np.isfinite(values)))


def _any_finite_row(points: np.ndarray) -> bool:
    """Whether any row of (N, 3) points is all finite."""
    # Almost every cloud has a finite point among its first rows; spare the full pass.
    return any(finite_rows(rows).any() for rows in (points[:4096], points))


def _to_index(v: np.ndarray) -> np.ndarray:
    """(N,) any numeric -> (N,) int64, requiring whole non-negative numbers."""
    if v.dtype.kind == "f" and not (np.isfinite(v).all() and (v == np.round(v)).all()):
        raise BadFile("index field holds values that are not whole numbers")
    out = v.astype(np.int64)
    if (out < 0).any():
        raise BadFile("index field holds negative values")
    return out


def _to_int64(v: np.ndarray, fill: int) -> np.ndarray:
    """(N,) any numeric -> (N,) int64; non-finite floats become `fill`."""
    if v.dtype.kind == "f":
        v = np.where(np.isfinite(v), v, fill)
    return v.astype(np.int64)


def _to_uint8(v: np.ndarray) -> np.ndarray:
    """(N,) colour channel -> (N,) uint8; float channels are taken to be 0..1."""
    if v.dtype == np.uint8:
        return np.array(v)
    if v.dtype.kind == "f":
        v = np.nan_to_num(v.astype(np.float64)) * 255.0
    return np.clip(np.rint(v), 0, 255).astype(np.uint8)


def _unpack_rgb(v: np.ndarray) -> np.ndarray:
    """(N,) packed 0x??RRGGBB colours -> (N, 3) uint8 R, G, B.

    4-byte fields (float32, uint32, int32) hold the bits directly. A float64 array comes
    from an ascii PCD whose rgb is TYPE F: PCL writes those as the integer value of the
    bits, pypcd4 as the float itself, so whole numbers are taken as the integer.
    """
    if v.itemsize == 4:
        bits = v.astype(v.dtype.newbyteorder("=")).view(np.uint32)
    else:
        whole = np.isfinite(v) & (v >= 0) & (v < 2**32) & (v == np.round(v))
        as_float = v.astype(np.float32).view(np.uint32)
        bits = np.where(whole, np.where(whole, v, 0).astype(np.uint32), as_float)
    rgb = np.empty((len(bits), 3), dtype=np.uint8)
    rgb[:, 0] = (bits >> 16) & 0xFF
    rgb[:, 1] = (bits >> 8) & 0xFF
    rgb[:, 2] = bits & 0xFF
    return rgb
