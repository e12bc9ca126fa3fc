"""PLY files, through plyfile: the reader (header bounded and checked before plyfile reads the
data) and the writer of the binary little-endian PLY that `read_cloud` restores exactly."""

from __future__ import annotations

import io
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import BinaryIO

import numpy as np
import plyfile

from topgrasp.io.atomic import atomic_output
from topgrasp.io.cloud_format import PLY_COLOR, RESERVED, XYZ, BadFile, Fields, fitting
from topgrasp.io.limits import MAX_TEXT_BYTES
from topgrasp.model import Cloud

_PLY_ENCODING = {"<": "binary_little_endian", ">": "binary_big_endian"}


def read_ply(path: Path) -> Fields:
    """Parse a PLY file with plyfile: the header read here (bounded, see `_ply_header`), the
    elements up to `vertex` by plyfile (binary vertex data memory-mapped, not looped over);
    elements after it (a mesh's faces) are not read, only checked to fit the file."""
    try:
        with open(path, "rb") as f:
            ply, start = _ply_header(f)
            _check_ply_size(ply, os.fstat(f.fileno()).st_size - start)
            f.seek(start)
            stream = io.TextIOWrapper(f, "ascii") if ply.text else f
            for element in ply.elements:
                # plyfile's per-element reader (what PlyData.read calls for each element)
                element._read(stream, ply.text, ply.byte_order, mmap="c", known_list_len={})
                if element.name == "vertex":
                    break
    except plyfile.PlyHeaderParseError as e:
        if e.message == "early end-of-file":
            raise BadFile("truncated PLY header (no end_header line)") from None
        if e.line == 1:
            raise BadFile("not a PLY file (it does not start with 'ply')") from None
        raise BadFile(f"not a valid PLY file: header line {e.line}: {e.message[:200]}") from None
    except plyfile.PlyElementParseError as e:
        raise BadFile(_ply_element_problem(path, e)) from None
    except UnicodeDecodeError:
        raise BadFile("not a PLY file (the header or ascii data is not ASCII text)") from None
    except BadFile:
        raise
    except Exception as e:  # anything else plyfile or numpy may raise on a bad file
        raise BadFile(f"not a valid PLY file: {type(e).__name__}: {str(e)[:200]}") from None

    if "vertex" not in ply:
        names = " ".join(el.name for el in ply.elements) or "none"
        raise BadFile(f"no 'vertex' element (elements: {names[:200]})")
    vertex = ply["vertex"]
    scalars = [p.name for p in vertex.properties if not isinstance(p, plyfile.PlyListProperty)]
    comments = tuple(ply.comments) + tuple(c for el in ply.elements for c in el.comments)
    encoding = "ascii" if ply.text else _PLY_ENCODING[ply.byte_order]
    return Fields(
        names=tuple(p.name for p in vertex.properties),
        arrays={k: vertex.data[k] for k in scalars},
        format=f"ply {encoding}",
        grid=_ply_grid(ply.obj_info),
        exact=False,
        comments=comments,
    )


#: The most rows with list properties read (the vertex element's, or an element's before
#: it): plyfile reads such rows one by one, ~10 us and ~140 bytes of Python objects a row
#: even when its lists are empty (one byte on disk), so 10 s and 140 MB at most.
MAX_LIST_ROWS = 1_000_000

_PLY_BYTE_ORDER = {"ascii": "=", "binary_little_endian": "<", "binary_big_endian": ">"}


def _ply_header(f: BinaryIO) -> tuple[plyfile.PlyData, int]:
    """The PLY header at the start of `f` (its elements without data) and the offset where
    the data starts. Read in chunks up to MAX_TEXT_BYTES (plyfile reads a header one byte at
    a time, with no bound) and parsed by plyfile's own header parser, so the grammar and its
    errors (PlyHeaderParseError) are plyfile's."""
    head = bytearray(f.read(65536))
    if head[:3] != b"ply":
        raise plyfile.PlyHeaderParseError("expected 'ply'", 1)
    newline = b"\r\n" if head[3:5] == b"\r\n" else head[3:4]
    if newline not in (b"\n", b"\r", b"\r\n"):
        raise plyfile.PlyHeaderParseError("unexpected characters after 'ply'", 1)
    marker = newline + b"end_header" + newline
    while (end := head.find(marker)) < 0 and len(head) <= MAX_TEXT_BYTES:
        chunk = f.read(1 << 20)
        if not chunk:
            break
        head += chunk
    if end > MAX_TEXT_BYTES or (end < 0 and len(head) > MAX_TEXT_BYTES):
        raise BadFile(f"PLY header longer than {MAX_TEXT_BYTES} bytes (no end_header line)")
    start = 3 + len(newline)
    stop = len(head) if end < 0 else end + len(marker)
    # without end_header, the complete lines there are: plyfile's parser says what is wrong
    lines = bytes(head[start:stop]).decode("ascii").split(newline.decode())
    lines = lines[:-1]  # after the last line break: empty, or a cut line
    start = stop
    parser = plyfile._PlyHeaderParser(lines)  # as PlyData.read parses, without its byte loop
    ply = plyfile.PlyData(
        [plyfile.PlyElement(*e) for e in parser.elements],
        parser.format == "ascii",
        _PLY_BYTE_ORDER[parser.format],
        parser.comments,
        parser.obj_info,
    )
    return ply, start


def _check_ply_size(ply: plyfile.PlyData, size: int) -> None:
    """Raise unless the `size` bytes of data after the header can hold every element the
    header declares, each row at its smallest (empty lists; in ascii one character per value
    and one space or line break after it): plyfile allocates each element's rows before
    reading them, so a header must not promise more rows than the file has bytes for."""
    encoding = "ascii" if ply.text else _PLY_ENCODING[ply.byte_order]
    used, reading = 0, True
    for el in ply.elements:
        what = "vertices" if el.name == "vertex" else f"'{el.name}' elements"
        if el.count < 0:
            raise BadFile(f"bad PLY header: element '{el.name}' count {el.count}")
        lists = [p.name for p in el.properties if isinstance(p, plyfile.PlyListProperty)]
        if ply.text:
            row = 2 * len(el.properties) or 1
        else:
            row = (
                sum(
                    np.dtype(
                        p.len_dtype if isinstance(p, plyfile.PlyListProperty) else p.val_dtype
                    ).itemsize
                    for p in el.properties
                )
                or 1
            )
        room = max(size - used, 0) + (1 if ply.text else 0)  # the last line may lack its \n
        if el.count * row > room:
            held = room // row
            exact = not ply.text and not lists
            raise BadFile(
                f"truncated {encoding} PLY: header declares {el.count} {what}, "
                f"file holds {held if exact else f'at most {held}'}"
            )
        if reading and lists and el.count > MAX_LIST_ROWS:
            raise BadFile(
                f"{el.count} {what} with list properties ({lists[0][:40]}); topgrasp "
                f"reads at most {MAX_LIST_ROWS} rows with lists (plyfile reads them "
                f"one by one)"
            )
        used += el.count * row
        reading = reading and el.name != "vertex"


def _ply_element_problem(path: Path, e: plyfile.PlyElementParseError) -> str:
    """Describe plyfile's element error, as truncation when that is what it is."""
    encoding = _ply_header_format(path)
    name = e.element.name if e.element is not None else "?"
    what = "vertices" if name == "vertex" else f"'{name}' elements"
    declared = e.element.count if e.element is not None else "?"
    truncated = e.message == "early end-of-file"
    if encoding == "ascii" and e.message in ("early end-of-line", "malformed input"):
        # A file cut inside its last line shows up as a short (or garbled) final row.
        with open(path, "rb") as f:
            f.seek(-1, os.SEEK_END)
            truncated = f.read(1) != b"\n"
    if truncated:
        return f"truncated {encoding} PLY: header declares {declared} {what}, file holds {e.row}"
    return f"malformed {encoding} PLY data: {e}"


def _ply_header_format(path: Path) -> str:
    """The encoding named on the header's `format` line, or "binary" if unreadable."""
    with open(path, "rb") as f:
        head = f.read(65536)
    m = re.search(rb"^format\s+(\w+)", head, re.MULTILINE)
    return m.group(1).decode() if m else "binary"


def _ply_grid(obj_info: Sequence[str]) -> tuple[int, int] | None:
    """(width, height) from `obj_info width W` / `obj_info height H` lines, if any."""
    found: dict[str, int] = {}
    for line in obj_info:
        parts = line.split()
        if len(parts) == 2 and parts[0] in ("width", "height"):
            try:
                found[parts[0]] = int(parts[1])
            except ValueError:
                raise BadFile(
                    f"bad header line 'obj_info {line}' (expected a whole number)"
                ) from None
    if not found:
        return None
    if "width" not in found:
        raise BadFile("header has 'obj_info height' but no 'obj_info width'")
    width, height = found["width"], found.get("height", 1)
    if width < 1 or height < 1:
        raise BadFile(f"bad obj_info grid {width}x{height}")
    return width, height


def write_ply(
    path: str | Path,
    cloud: Cloud,
    columns: Mapping[str, np.ndarray] | None = None,
    comments: Sequence[str] = (),
    coordinates: str = "double",
) -> None:
    """Write `cloud` as a binary little-endian PLY that `read_cloud` restores exactly.

    Vertex properties: x y z double (or "float", half the size, for clouds straight from a
    sensor: they were float32 to begin with); red green blue uchar (if colours); label int
    (if labels); index uint (left out when it is just 0..N-1, what read_cloud assumes); then
    each column of `columns` ((N,) each): bool -> uchar (read back as uint8), integers ->
    int (must fit int32, read back as int32), floats -> double.
    The grid goes into `obj_info width` / `obj_info height` lines when the cloud is
    organized or its width is not N. Raises ValueError for data PLY cannot hold.
    """
    xyz_type = np.dtype({"double": "<f8", "float": "<f4"}[coordinates])
    points = np.asarray(cloud.points, dtype=np.float64)
    n = len(points)
    if points.shape != (n, 3):
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    props: list[tuple[str, np.dtype, np.ndarray]] = [
        (c, xyz_type, points[:, j]) for j, c in enumerate(XYZ)
    ]
    if cloud.colors is not None:
        colors = np.asarray(cloud.colors)
        if colors.shape != (n, 3):
            raise ValueError(f"colors must have shape ({n}, 3), got {colors.shape}")
        props += [(c, np.dtype("u1"), colors[:, j]) for j, c in enumerate(PLY_COLOR)]
    if cloud.labels is not None:
        props.append(("label", np.dtype("<i4"), fitting(cloud.labels, n, np.int32, "labels")))
    index = fitting(cloud.index, n, np.uint32, "index")
    if not np.array_equal(index, np.arange(n)):
        props.append(("index", np.dtype("<u4"), index))
    for name, values in (columns or {}).items():
        props.append(_column_property(name, values, n))

    comments = list(comments)
    for c in comments:
        _check_comment(c)
    obj_info = []
    if cloud.height > 1 or (cloud.width and cloud.width != n):
        cells = cloud.width * cloud.height
        if n > cells or (n and int(np.max(cloud.index)) >= cells):
            raise ValueError(
                f"grid {cloud.width}x{cloud.height} cannot hold the cloud's "
                f"{n} points at their index"
            )
        obj_info = [f"width {cloud.width}", f"height {cloud.height}"]

    vertex = np.empty(n, dtype=[(name, dt) for name, dt, _ in props])
    for name, _, values in props:
        vertex[name] = values
    ply = plyfile.PlyData(
        [plyfile.PlyElement.describe(vertex, "vertex")],
        text=False,
        byte_order="<",
        comments=comments,
        obj_info=obj_info,
    )
    with atomic_output(path) as tmp:
        ply.write(str(tmp))


def _column_property(name: str, values: np.ndarray, n: int) -> tuple[str, np.dtype, np.ndarray]:
    """The PLY property (name, dtype, values) for one extra column."""
    if not name or not name.isascii() or any(ch.isspace() for ch in name):
        raise ValueError(f"column name {name!r} is not a valid PLY property name")
    if name in RESERVED:
        raise ValueError(f"column name {name!r} is reserved for the cloud's own fields")
    values = np.asarray(values)
    if values.shape != (n,):
        raise ValueError(f"column {name!r} must have shape ({n},), got {values.shape}")
    kind = values.dtype.kind
    if kind == "b":
        return name, np.dtype("u1"), values
    if kind in "iu":
        return name, np.dtype("<i4"), fitting(values, n, np.int32, f"column {name!r}")
    if kind == "f":
        return name, np.dtype("<f8"), values
    raise ValueError(f"column {name!r} has unsupported dtype {values.dtype}")


def _check_comment(comment: str) -> None:
    """Raise ValueError for a comment that would not come back unchanged from a PLY header."""
    if "\n" in comment or "\r" in comment:
        raise ValueError(f"PLY comment contains a line break: {comment[:40]!r}")
    if not comment.isascii():
        raise ValueError(f"PLY comment is not ASCII: {comment[:40]!r}")
    if comment != comment.rstrip():
        # PLY readers strip header lines, so trailing whitespace would be lost.
        raise ValueError(f"PLY comment ends in whitespace: {comment[:40]!r}")
