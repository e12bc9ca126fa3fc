"""PCD files, through pypcd4: the reader (header and data size checked before pypcd4 allocates
anything; ascii data parsed with numpy) and the writer, for other tools."""

from __future__ import annotations

import io
import os
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import BinaryIO

import numpy as np

from topgrasp.io.atomic import atomic_output
from topgrasp.io.cloud_format import PACKED_COLOR, XYZ, BadFile, Fields, fitting
from topgrasp.model import Cloud

_PCD_KEYWORDS = (
    "VERSION",
    "FIELDS",
    "SIZE",
    "TYPE",
    "COUNT",
    "WIDTH",
    "HEIGHT",
    "VIEWPOINT",
    "POINTS",
    "DATA",
)


def read_pcd(path: Path) -> Fields:
    """Parse a PCD file: header checked here, binary data decoded by pypcd4."""
    # imported here: pypcd4 brings pydantic (~60 ms), which PLY-only commands never need
    from pypcd4 import Encoding, MetaData, PointCloud

    with open(path, "rb") as f:
        lines = _pcd_header_lines(f)
        try:
            meta = MetaData.parse_header(lines)
        except Exception as e:  # pydantic's ValidationError, or a number that does not parse
            raise BadFile(f"bad PCD header: {_validation_summary(e)}") from None
        # the names as pypcd4 read them (its header pattern stops at a character it does not
        # expect, so it may see fewer than split() does), its random names of "_" undone
        raw_names = ["_" if name.startswith("#$%&~~") else name for name in meta.fields]
        lengths = (len(meta.fields), len(meta.size), len(meta.type), len(meta.count))
        if len(set(lengths)) != 1:
            raise BadFile(
                "bad PCD header: FIELDS, SIZE, TYPE and COUNT have {}, {}, {} and {} "
                "entries".format(*lengths)
            )
        repeated = next(
            (name for i, name in enumerate(raw_names) if name != "_" and name in raw_names[:i]),
            None,
        )
        if repeated is not None:
            raise BadFile(f"bad PCD header: field {repeated[:40]!r} appears twice in FIELDS")

        n, w, h = meta.points, meta.width, meta.height
        if w * h != n:
            raise BadFile(f"WIDTH*HEIGHT = {w}*{h} = {w * h} but POINTS = {n}")
        encoding = (
            "binary_compressed" if meta.data == Encoding.BINARYSCOMPRESSED else meta.data.value
        )
        # before pypcd4 builds a dtype of sum(COUNT) fields and allocates POINTS rows of it
        _check_pcd_size(f, encoding, n, meta.size, meta.count)
        try:
            dtype = meta.build_dtype()
        except KeyError as e:
            raise BadFile(f"bad PCD header: unsupported TYPE/SIZE {e.args[0]}") from None
        if encoding == "ascii":
            table = _pcd_ascii(f.read(), dtype, n)
        else:
            f.seek(0)
            try:
                table = PointCloud.from_fileobj(f).pc_data
            except Exception as e:  # lzf or numpy on corrupt data
                raise BadFile(f"corrupt {encoding} PCD data: {type(e).__name__}: {e}") from None

    # Map the file's names onto pypcd4's dtype names: "_" padding fields get random names
    # there (and are dropped here), COUNT k > 1 fields become k "name__000i" columns.
    arrays: dict[str, np.ndarray] = {}
    for raw, field, count in zip(raw_names, meta.fields, meta.count):
        if raw == "_":
            continue
        if count == 1:
            arrays[raw] = table[field]
        else:
            for i in range(count):
                arrays[f"{raw}__{i:04d}"] = table[f"{field}__{i:04d}"]
    return Fields(
        names=tuple(raw_names), arrays=arrays, format=f"pcd {encoding}", grid=(w, h), exact=True
    )


def _pcd_header_lines(f: BinaryIO) -> list[str]:
    """The header's keyword lines (comments dropped); leaves `f` where the data starts."""
    lines: list[str] = []
    while True:
        raw = f.readline(65536)
        if not raw.endswith(b"\n"):
            raise BadFile(
                "truncated PCD header (no DATA line)"
                if lines
                else "not a PCD file (no header line)"
            )
        try:
            line = raw.decode("ascii").strip()
        except UnicodeDecodeError:
            raise BadFile("not a PCD file (the header is not ASCII text)") from None
        if not line or line.startswith("#"):
            continue
        keyword = line.split()[0]
        if keyword not in _PCD_KEYWORDS:
            raise BadFile(f"not a PCD file (unexpected header line {line[:40]!r})")
        # pypcd4 keeps the last of a repeated line (and reads ten lines at most)
        if any(seen.split()[0] == keyword for seen in lines):
            raise BadFile(f"bad PCD header: two {keyword} lines")
        lines.append(line)
        if keyword == "DATA":
            break
    if not any(line.split()[0] == "FIELDS" for line in lines):
        raise BadFile("bad PCD header: no FIELDS line")
    return lines


def _validation_summary(e: Exception) -> str:
    """One short line from a pydantic ValidationError (or any exception)."""
    errors = getattr(e, "errors", None)
    if callable(errors):
        try:
            return "; ".join(
                f"{'.'.join(map(str, err['loc'])).upper()}: {err['msg']}" for err in errors()
            )
        except Exception:
            pass
    return f"{type(e).__name__}: {e}"


#: The most values a PCD point may have (the sum of COUNT): PCL's largest descriptor,
#: SHOT1344, has 1353; pypcd4 makes a named numpy field of each.
MAX_PCD_VALUES = 65536

#: How many times its size lzf data can decompress to at most: a back-reference of 3 bytes
#: copies up to 264 (LZF's format), so 88; this leaves room.
MAX_LZF_RATIO = 100


def _check_pcd_size(
    f: BinaryIO, encoding: str, n: int, sizes: Sequence[int], counts: Sequence[int]
) -> None:
    """Raise if the data after the header (at `f`, which is left there) cannot hold the
    `n` points the header declares, each of sum(counts) values of `sizes` bytes.

    Checked before anything is allocated for them: binary data must hold n rows (pypcd4
    would not notice data cut at a point boundary: np.frombuffer just returns fewer
    points), binary_compressed data must decompress to exactly that and can do so only
    within lzf's ratio, and ascii data needs at least two characters a value.
    """
    values = sum(counts)
    if values > MAX_PCD_VALUES:
        raise BadFile(
            f"bad PCD header: {values} values a point (sum of COUNT); topgrasp reads "
            f"at most {MAX_PCD_VALUES}"
        )
    if n == 0:
        return
    itemsize = sum(s * c for s, c in zip(sizes, counts))
    start = f.tell()
    size = os.fstat(f.fileno()).st_size - start
    if encoding == "ascii":
        if n * values * 2 - 1 > size:
            raise BadFile(
                f"truncated ascii PCD: header declares {n} points, file holds at most "
                f"{(size + 1) // (2 * values)}"
            )
        return
    if encoding == "binary":
        if size < n * itemsize:
            raise BadFile(
                f"truncated binary PCD: header declares {n} points, file holds {size // itemsize}"
            )
        return
    if size < 8:
        raise BadFile(
            f"truncated binary_compressed PCD: header declares {n} points, "
            f"file ends before the compressed data"
        )
    packed, unpacked = struct.unpack("<II", f.read(8))
    f.seek(start)
    if size - 8 < packed:
        raise BadFile(
            f"truncated binary_compressed PCD: header declares {n} points in "
            f"{packed} compressed bytes, file holds {size - 8}"
        )
    if unpacked != n * itemsize:
        raise BadFile(
            f"corrupt binary_compressed PCD: data decompresses to {unpacked} bytes, "
            f"{n} points need {n * itemsize}"
        )
    if unpacked > MAX_LZF_RATIO * packed:
        raise BadFile(
            f"corrupt binary_compressed PCD: {packed} compressed bytes cannot hold the "
            f"{unpacked} that {n} points need"
        )


def _pcd_ascii(payload: bytes, dtype: np.dtype, n: int) -> np.ndarray:
    """Parse ascii PCD rows into a structured (n,) array.

    Done with numpy directly rather than pypcd4, to split on any whitespace and to read
    `rgb`/`rgba` TYPE F columns as float64: PCL writes those as the integer value of the
    packed bits, which float32 would round.
    """
    if n == 0:
        return np.empty(0, dtype)
    fields = [
        (name, np.float64 if name in PACKED_COLOR and dtype[name] == np.float32 else dtype[name])
        for name in dtype.names  # type: ignore[union-attr]
    ]
    try:
        table = np.loadtxt(io.BytesIO(payload), dtype=fields, ndmin=1, comments=None)
    except ValueError as e:
        if not payload.rstrip(b" \t\r").endswith(b"\n"):
            rows = sum(1 for line in payload.split(b"\n")[:-1] if line.strip())
            raise BadFile(
                f"truncated ascii PCD: header declares {n} points, "
                f"file holds {rows} (and a cut row)"
            ) from None
        raise BadFile(f"malformed ascii PCD data: {str(e).splitlines()[0]}") from None
    if len(table) != n:
        what = "truncated" if len(table) < n else "inconsistent"
        raise BadFile(f"{what} ascii PCD: header declares {n} points, file holds {len(table)}")
    return table


def write_pcd(path: str | Path, cloud: Cloud, encoding: str = "binary") -> None:
    """Write `cloud` as PCD ("ascii", "binary" or "binary_compressed") via pypcd4.

    Fields: x y z float32; rgb (uint32 packed 0x00RRGGBB, which PCL reads like its float
    rgb, and which pypcd4's ascii writer does not round) if colours; label (uint32, or
    int32 if negative) if labels. WIDTH/HEIGHT come from the cloud when it is organized
    and its grid holds exactly N points; otherwise the PCD is unorganized (WIDTH=N).
    """
    if encoding not in ("ascii", "binary", "binary_compressed"):
        raise ValueError(
            f"unknown PCD encoding {encoding!r} (expected ascii, binary or binary_compressed)"
        )
    points = np.asarray(cloud.points)
    n = len(points)
    if points.shape != (n, 3):
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    arrays: list[np.ndarray] = [points[:, j].astype(np.float32) for j in range(3)]
    types: list[type] = [np.float32] * 3
    fields = list(XYZ)
    if cloud.colors is not None:
        c = np.asarray(cloud.colors).astype(np.uint32)
        arrays.append((c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2])
        fields.append("rgb")
        types.append(np.uint32)
    if cloud.labels is not None:
        labels = np.asarray(cloud.labels)
        kind = np.uint32 if n == 0 or labels.min() >= 0 else np.int32
        arrays.append(fitting(labels, n, kind, "labels").astype(kind))
        fields.append("label")
        types.append(kind)
    from pypcd4 import Encoding, PointCloud

    pc = PointCloud.from_points(arrays, fields, types)
    if cloud.organized and cloud.width * cloud.height == n:
        pc.metadata = pc.metadata.derive(width=cloud.width, height=cloud.height)
    with atomic_output(path) as tmp:
        pc.save(tmp, encoding=Encoding(encoding))
