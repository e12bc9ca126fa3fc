"""Read and write point cloud files: PLY (via plyfile) and PCD (via pypcd4).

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
import io
import os
import re
import struct
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
import plyfile

from topgrasp.errors import InputError
from topgrasp.io.atomic import atomic_output
from topgrasp.io.limits import MAX_COORDINATE, MAX_TEXT_BYTES
from topgrasp.model import Cloud, Source

SUPPORTED_EXTENSIONS = (".ply", ".pcd")

# Fields that become part of `Cloud` rather than `CloudFile.columns`.
_XYZ = ("x", "y", "z")
_PLY_COLOR = ("red", "green", "blue")
_PACKED_COLOR = ("rgb", "rgba")
_RESERVED = frozenset(_XYZ + _PLY_COLOR + _PACKED_COLOR + ("alpha", "label", "index"))

_PCD_KEYWORDS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT",
                 "VIEWPOINT", "POINTS", "DATA")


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


@dataclass
class _Fields:
    """What a format reader hands to `_assemble`.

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


class _Bad(Exception):
    """A problem with the file, described without the path (added by `read_cloud`)."""


# ----------------------------------------------------------------------------- reading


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
            raise _Bad("no such file") from None
        except OSError as e:
            raise _Bad(f"cannot read: {e.strerror}") from None
        if p.is_dir():
            raise _Bad("is a directory, not a point cloud file")
        ext = p.suffix.lower()
        if ext not in SUPPORTED_EXTENSIONS:
            what = f"unsupported extension '{p.suffix}'" if p.suffix else "no file extension"
            raise _Bad(f"{what} (supported: {', '.join(SUPPORTED_EXTENSIONS)})")
        if size == 0:
            raise _Bad("empty file (0 bytes)")
        try:
            with open(p, "rb") as f:
                sha = hashlib.file_digest(f, "sha256").hexdigest()
            with _quiet():
                fields = _read_pcd(p) if ext == ".pcd" else _read_ply(p)
                return _assemble(name, sha, fields, allow_empty)
        except OSError as e:
            raise _Bad(f"cannot read: {e.strerror}") from None
    except _Bad as e:
        # Library messages may span lines; the CLI prints one.
        raise InputError(f"{name}: {' '.join(str(e).split())}") from None


@contextmanager
def _quiet() -> Iterator[None]:
    """Keep library and numpy warnings (e.g. loadtxt "no data", NaN casts) off stderr."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        yield


def _assemble(name: str, sha: str, f: _Fields, allow_empty: bool) -> CloudFile:
    """Build the CloudFile from the fields a format reader found, checking them."""
    missing = [c for c in _XYZ if c not in f.arrays]
    if missing:
        raise _Bad(f"missing field(s) {' '.join(missing)} (fields: {' '.join(f.names) or 'none'})")
    n = len(f.arrays["x"])
    if n == 0 and not allow_empty:
        raise _Bad("no points (the header declares 0)")

    points = np.empty((n, 3), dtype=np.float64)
    for j, c in enumerate(_XYZ):
        points[:, j] = f.arrays[c]
    used = set(_XYZ)

    index = np.arange(n, dtype=np.int64)
    if "index" in f.arrays:
        index = _to_index(f.arrays["index"])
        used.add("index")

    colors = None
    packed = next((c for c in _PACKED_COLOR if c in f.arrays
                   and (f.arrays[c].itemsize == 4 or f.arrays[c].dtype == np.float64)), None)
    if packed is not None:
        colors = _unpack_rgb(f.arrays[packed])
        used.add(packed)
    elif all(c in f.arrays for c in _PLY_COLOR):
        colors = np.stack([_to_uint8(f.arrays[c]) for c in _PLY_COLOR], axis=1)
        used.update(_PLY_COLOR + ("alpha",))

    labels = None
    if "label" in f.arrays:
        labels = _to_int64(f.arrays["label"], fill=-1)
        used.add("label")

    width, height = f.grid if f.grid is not None else (n, 1)
    if width * height > max(n, MAX_GRID_CELLS):
        # results and pictures spread the rows over the grid (Cloud.filled): 43 bytes a cell
        raise _Bad(f"grid {width}x{height} of {width * height} cells for {n} points; topgrasp "
                   f"reads grids of at most {MAX_GRID_CELLS} cells beyond the points")
    if width * height != n and n > 0:
        if f.exact:
            raise _Bad(f"WIDTH*HEIGHT = {width}*{height} = {width * height} but POINTS = {n}")
        if "index" not in f.arrays or n > width * height or index.max() >= width * height:
            raise _Bad(f"obj_info grid {width}x{height} = {width * height} points does not fit "
                       f"the {n} vertices (needs as many vertices, or an index column within it)")

    if n > 0 and not _any_finite_row(points):
        raise _Bad(f"no finite points (all {n} have NaN or infinite coordinates)")
    largest = _largest_coordinate(points)
    if largest > MAX_COORDINATE:
        raise _Bad(f"a coordinate of {largest:.3g}; topgrasp reads coordinates within "
                   f"+-{MAX_COORDINATE:.0e} (a scene in metres or millimetres)")

    columns = {k: np.array(v, dtype=v.dtype.newbyteorder("="))
               for k, v in f.arrays.items() if k not in used and k not in _RESERVED}
    cloud = Cloud(points=points, index=index, colors=colors, labels=labels,
                  width=int(width), height=int(height))
    source = Source(path=name, sha256=sha, format=f.format, n_points=n,
                    width=int(width), height=int(height), fields=f.names)
    return CloudFile(cloud=cloud, source=source, columns=columns, comments=f.comments)


#: The most grid cells beyond the rows a file may declare (PLY obj_info with an `index`
#: column: a cropped organized scan): 4096 x 4096.
MAX_GRID_CELLS = 2**24


def _largest_coordinate(points: np.ndarray) -> float:
    """The largest magnitude of a finite coordinate of (N, 3) points (0 when there is none)."""
    return max((float(np.max(np.abs(c), initial=0.0, where=np.isfinite(c)))
                for c in points.T), default=0.0)


def _any_finite_row(points: np.ndarray) -> bool:
    """Whether any row of (N, 3) points is all finite."""
    # Almost every cloud has a finite point among its first rows; spare the full pass.
    return any(np.isfinite(rows).all(axis=1).any() for rows in (points[:4096], points))


def _to_index(v: np.ndarray) -> np.ndarray:
    """(N,) any numeric -> (N,) int64, requiring whole non-negative numbers."""
    if v.dtype.kind == "f" and not (np.isfinite(v).all() and (v == np.round(v)).all()):
        raise _Bad("index field holds values that are not whole numbers")
    out = v.astype(np.int64)
    if (out < 0).any():
        raise _Bad("index field holds negative values")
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


# PLY ---------------------------------------------------------------------------------

_PLY_ENCODING = {"<": "binary_little_endian", ">": "binary_big_endian"}


def _read_ply(path: Path) -> _Fields:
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
            raise _Bad("truncated PLY header (no end_header line)") from None
        if e.line == 1:
            raise _Bad("not a PLY file (it does not start with 'ply')") from None
        raise _Bad(f"not a valid PLY file: header line {e.line}: {e.message[:200]}") from None
    except plyfile.PlyElementParseError as e:
        raise _Bad(_ply_element_problem(path, e)) from None
    except UnicodeDecodeError:
        raise _Bad("not a PLY file (the header or ascii data is not ASCII text)") from None
    except _Bad:
        raise
    except Exception as e:  # anything else plyfile or numpy may raise on a bad file
        raise _Bad(f"not a valid PLY file: {type(e).__name__}: {str(e)[:200]}") from None

    if "vertex" not in ply:
        names = " ".join(el.name for el in ply.elements) or "none"
        raise _Bad(f"no 'vertex' element (elements: {names[:200]})")
    vertex = ply["vertex"]
    scalars = [p.name for p in vertex.properties if not isinstance(p, plyfile.PlyListProperty)]
    comments = tuple(ply.comments) + tuple(c for el in ply.elements for c in el.comments)
    encoding = "ascii" if ply.text else _PLY_ENCODING[ply.byte_order]
    return _Fields(names=tuple(p.name for p in vertex.properties),
                   arrays={k: vertex.data[k] for k in scalars},
                   format=f"ply {encoding}",
                   grid=_ply_grid(ply.obj_info), exact=False, comments=comments)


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
        raise _Bad(f"PLY header longer than {MAX_TEXT_BYTES} bytes (no end_header line)")
    start = 3 + len(newline)
    stop = len(head) if end < 0 else end + len(marker)
    # without end_header, the complete lines there are: plyfile's parser says what is wrong
    lines = bytes(head[start:stop]).decode("ascii").split(newline.decode())
    lines = lines[:-1]  # after the last line break: empty, or a cut line
    start = stop
    parser = plyfile._PlyHeaderParser(lines)  # as PlyData.read parses, without its byte loop
    ply = plyfile.PlyData([plyfile.PlyElement(*e) for e in parser.elements],
                          parser.format == "ascii", _PLY_BYTE_ORDER[parser.format],
                          parser.comments, parser.obj_info)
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
            raise _Bad(f"bad PLY header: element '{el.name}' count {el.count}")
        lists = [p.name for p in el.properties if isinstance(p, plyfile.PlyListProperty)]
        if ply.text:
            row = 2 * len(el.properties) or 1
        else:
            row = sum(np.dtype(p.len_dtype if isinstance(p, plyfile.PlyListProperty)
                               else p.val_dtype).itemsize for p in el.properties) or 1
        room = max(size - used, 0) + (1 if ply.text else 0)  # the last line may lack its \n
        if el.count * row > room:
            held = room // row
            exact = not ply.text and not lists
            raise _Bad(f"truncated {encoding} PLY: header declares {el.count} {what}, file holds "
                       f"{held if exact else f'at most {held}'}")
        if reading and lists and el.count > MAX_LIST_ROWS:
            raise _Bad(f"{el.count} {what} with list properties ({lists[0][:40]}); topgrasp "
                       f"reads at most {MAX_LIST_ROWS} rows with lists (plyfile reads them "
                       f"one by one)")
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
                raise _Bad(f"bad header line 'obj_info {line}' (expected a whole number)") from None
    if not found:
        return None
    if "width" not in found:
        raise _Bad("header has 'obj_info height' but no 'obj_info width'")
    width, height = found["width"], found.get("height", 1)
    if width < 1 or height < 1:
        raise _Bad(f"bad obj_info grid {width}x{height}")
    return width, height


# PCD ---------------------------------------------------------------------------------


def _read_pcd(path: Path) -> _Fields:
    """Parse a PCD file: header checked here, binary data decoded by pypcd4."""
    # imported here: pypcd4 brings pydantic (~60 ms), which PLY-only commands never need
    from pypcd4 import Encoding, MetaData, PointCloud

    with open(path, "rb") as f:
        lines = _pcd_header_lines(f)
        try:
            meta = MetaData.parse_header(lines)
        except Exception as e:  # pydantic's ValidationError, or a number that does not parse
            raise _Bad(f"bad PCD header: {_validation_summary(e)}") from None
        # the names as pypcd4 read them (its header pattern stops at a character it does not
        # expect, so it may see fewer than split() does), its random names of "_" undone
        raw_names = ["_" if name.startswith("#$%&~~") else name for name in meta.fields]
        lengths = (len(meta.fields), len(meta.size), len(meta.type), len(meta.count))
        if len(set(lengths)) != 1:
            raise _Bad("bad PCD header: FIELDS, SIZE, TYPE and COUNT have {}, {}, {} and {} "
                       "entries".format(*lengths))
        repeated = next((name for i, name in enumerate(raw_names)
                         if name != "_" and name in raw_names[:i]), None)
        if repeated is not None:
            raise _Bad(f"bad PCD header: field {repeated[:40]!r} appears twice in FIELDS")

        n, w, h = meta.points, meta.width, meta.height
        if w * h != n:
            raise _Bad(f"WIDTH*HEIGHT = {w}*{h} = {w * h} but POINTS = {n}")
        encoding = "binary_compressed" if meta.data == Encoding.BINARYSCOMPRESSED \
            else meta.data.value
        # before pypcd4 builds a dtype of sum(COUNT) fields and allocates POINTS rows of it
        _check_pcd_size(f, encoding, n, meta.size, meta.count)
        try:
            dtype = meta.build_dtype()
        except KeyError as e:
            raise _Bad(f"bad PCD header: unsupported TYPE/SIZE {e.args[0]}") from None
        if encoding == "ascii":
            table = _pcd_ascii(f.read(), dtype, n)
        else:
            f.seek(0)
            try:
                table = PointCloud.from_fileobj(f).pc_data
            except Exception as e:  # lzf or numpy on corrupt data
                raise _Bad(f"corrupt {encoding} PCD data: {type(e).__name__}: {e}") from None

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
    return _Fields(names=tuple(raw_names), arrays=arrays, format=f"pcd {encoding}",
                   grid=(w, h), exact=True)


def _pcd_header_lines(f: BinaryIO) -> list[str]:
    """The header's keyword lines (comments dropped); leaves `f` where the data starts."""
    lines: list[str] = []
    while True:
        raw = f.readline(65536)
        if not raw.endswith(b"\n"):
            raise _Bad("truncated PCD header (no DATA line)" if lines
                       else "not a PCD file (no header line)")
        try:
            line = raw.decode("ascii").strip()
        except UnicodeDecodeError:
            raise _Bad("not a PCD file (the header is not ASCII text)") from None
        if not line or line.startswith("#"):
            continue
        keyword = line.split()[0]
        if keyword not in _PCD_KEYWORDS:
            raise _Bad(f"not a PCD file (unexpected header line {line[:40]!r})")
        # pypcd4 keeps the last of a repeated line (and reads ten lines at most)
        if any(seen.split()[0] == keyword for seen in lines):
            raise _Bad(f"bad PCD header: two {keyword} lines")
        lines.append(line)
        if keyword == "DATA":
            break
    if not any(line.split()[0] == "FIELDS" for line in lines):
        raise _Bad("bad PCD header: no FIELDS line")
    return lines


def _validation_summary(e: Exception) -> str:
    """One short line from a pydantic ValidationError (or any exception)."""
    errors = getattr(e, "errors", None)
    if callable(errors):
        try:
            return "; ".join(f"{'.'.join(map(str, err['loc'])).upper()}: {err['msg']}"
                             for err in errors())
        except Exception:
            pass
    return f"{type(e).__name__}: {e}"


#: The most values a PCD point may have (the sum of COUNT): PCL's largest descriptor,
#: SHOT1344, has 1353; pypcd4 makes a named numpy field of each.
MAX_PCD_VALUES = 65536

#: How many times its size lzf data can decompress to at most: a back-reference of 3 bytes
#: copies up to 264 (LZF's format), so 88; this leaves room.
MAX_LZF_RATIO = 100


def _check_pcd_size(f: BinaryIO, encoding: str, n: int, sizes: Sequence[int],
                    counts: Sequence[int]) -> None:
    """Raise if the data after the header (at `f`, which is left there) cannot hold the
    `n` points the header declares, each of sum(counts) values of `sizes` bytes.

    Checked before anything is allocated for them: binary data must hold n rows (pypcd4
    would not notice data cut at a point boundary: np.frombuffer just returns fewer
    points), binary_compressed data must decompress to exactly that and can do so only
    within lzf's ratio, and ascii data needs at least two characters a value.
    """
    values = sum(counts)
    if values > MAX_PCD_VALUES:
        raise _Bad(f"bad PCD header: {values} values a point (sum of COUNT); topgrasp reads "
                   f"at most {MAX_PCD_VALUES}")
    if n == 0:
        return
    itemsize = sum(s * c for s, c in zip(sizes, counts))
    start = f.tell()
    size = os.fstat(f.fileno()).st_size - start
    if encoding == "ascii":
        if n * values * 2 - 1 > size:
            raise _Bad(f"truncated ascii PCD: header declares {n} points, file holds at most "
                       f"{(size + 1) // (2 * values)}")
        return
    if encoding == "binary":
        if size < n * itemsize:
            raise _Bad(f"truncated binary PCD: header declares {n} points, "
                       f"file holds {size // itemsize}")
        return
    if size < 8:
        raise _Bad(f"truncated binary_compressed PCD: header declares {n} points, "
                   f"file ends before the compressed data")
    packed, unpacked = struct.unpack("<II", f.read(8))
    f.seek(start)
    if size - 8 < packed:
        raise _Bad(f"truncated binary_compressed PCD: header declares {n} points in "
                   f"{packed} compressed bytes, file holds {size - 8}")
    if unpacked != n * itemsize:
        raise _Bad(f"corrupt binary_compressed PCD: data decompresses to {unpacked} bytes, "
                   f"{n} points need {n * itemsize}")
    if unpacked > MAX_LZF_RATIO * packed:
        raise _Bad(f"corrupt binary_compressed PCD: {packed} compressed bytes cannot hold the "
                   f"{unpacked} that {n} points need")


def _pcd_ascii(payload: bytes, dtype: np.dtype, n: int) -> np.ndarray:
    """Parse ascii PCD rows into a structured (n,) array.

    Done with numpy directly rather than pypcd4, to split on any whitespace and to read
    `rgb`/`rgba` TYPE F columns as float64: PCL writes those as the integer value of the
    packed bits, which float32 would round.
    """
    if n == 0:
        return np.empty(0, dtype)
    fields = [(name, np.float64 if name in _PACKED_COLOR and dtype[name] == np.float32
               else dtype[name]) for name in dtype.names]
    try:
        table = np.loadtxt(io.BytesIO(payload), dtype=fields, ndmin=1, comments=None)
    except ValueError as e:
        if not payload.rstrip(b" \t\r").endswith(b"\n"):
            rows = sum(1 for line in payload.split(b"\n")[:-1] if line.strip())
            raise _Bad(f"truncated ascii PCD: header declares {n} points, "
                       f"file holds {rows} (and a cut row)") from None
        raise _Bad(f"malformed ascii PCD data: {str(e).splitlines()[0]}") from None
    if len(table) != n:
        what = "truncated" if len(table) < n else "inconsistent"
        raise _Bad(f"{what} ascii PCD: header declares {n} points, file holds {len(table)}")
    return table


# ----------------------------------------------------------------------------- writing


def write_cloud(path: str | Path, cloud: Cloud, columns: Mapping[str, np.ndarray] | None = None,
                comments: Sequence[str] = (), coordinates: str = "double") -> None:
    """Write `cloud` as a binary little-endian PLY that `read_cloud` restores exactly.

    Vertex properties: x y z double (or "float", half the size, for clouds straight from a
    sensor: they were float32 to begin with); red green blue uchar (if colours); label int
    (if labels); index uint (left out when it is just 0..N-1, what read_cloud assumes); then
    each column of `columns` ((N,) each): bool -> uchar (read back as uint8), integers ->
    int (must fit int32, read back as int32), floats -> double.
    The grid goes into `obj_info width` / `obj_info height` lines when the cloud is
    organized or its width is not N. Raises ValueError for data PLY cannot hold.
    """
    xyz_type = {"double": np.dtype("<f8"), "float": np.dtype("<f4")}[coordinates]
    points = np.asarray(cloud.points, dtype=np.float64)
    n = len(points)
    if points.shape != (n, 3):
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    props: list[tuple[str, np.dtype, np.ndarray]] = [
        (c, xyz_type, points[:, j]) for j, c in enumerate(_XYZ)]
    if cloud.colors is not None:
        colors = np.asarray(cloud.colors)
        if colors.shape != (n, 3):
            raise ValueError(f"colors must have shape ({n}, 3), got {colors.shape}")
        props += [(c, np.dtype("u1"), colors[:, j]) for j, c in enumerate(_PLY_COLOR)]
    if cloud.labels is not None:
        props.append(("label", np.dtype("<i4"), _fitting(cloud.labels, n, np.int32, "labels")))
    index = _fitting(cloud.index, n, np.uint32, "index")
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
            raise ValueError(f"grid {cloud.width}x{cloud.height} cannot hold the cloud's "
                             f"{n} points at their index")
        obj_info = [f"width {cloud.width}", f"height {cloud.height}"]

    vertex = np.empty(n, dtype=[(name, dt) for name, dt, _ in props])
    for name, _, values in props:
        vertex[name] = values
    ply = plyfile.PlyData([plyfile.PlyElement.describe(vertex, "vertex")], text=False,
                          byte_order="<", comments=comments, obj_info=obj_info)
    with atomic_output(path) as tmp:
        ply.write(str(tmp))


def _fitting(values: np.ndarray, n: int, dtype: type, what: str) -> np.ndarray:
    """(N,) integers checked to fit `dtype`, else ValueError."""
    values = np.asarray(values)
    if values.shape != (n,):
        raise ValueError(f"{what} must have shape ({n},), got {values.shape}")
    info = np.iinfo(dtype)
    if n and (values.min() < info.min or values.max() > info.max):
        raise ValueError(f"{what} do not fit {np.dtype(dtype).name}")
    return values


def _column_property(name: str, values: np.ndarray, n: int) -> tuple[str, np.dtype, np.ndarray]:
    """The PLY property (name, dtype, values) for one extra column."""
    if not name or not name.isascii() or any(ch.isspace() for ch in name):
        raise ValueError(f"column name {name!r} is not a valid PLY property name")
    if name in _RESERVED:
        raise ValueError(f"column name {name!r} is reserved for the cloud's own fields")
    values = np.asarray(values)
    if values.shape != (n,):
        raise ValueError(f"column {name!r} must have shape ({n},), got {values.shape}")
    kind = values.dtype.kind
    if kind == "b":
        return name, np.dtype("u1"), values
    if kind in "iu":
        return name, np.dtype("<i4"), _fitting(values, n, np.int32, f"column {name!r}")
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


def write_pcd(path: str | Path, cloud: Cloud, encoding: str = "binary") -> None:
    """Write `cloud` as PCD ("ascii", "binary" or "binary_compressed") via pypcd4.

    Fields: x y z float32; rgb (uint32 packed 0x00RRGGBB, which PCL reads like its float
    rgb, and which pypcd4's ascii writer does not round) if colours; label (uint32, or
    int32 if negative) if labels. WIDTH/HEIGHT come from the cloud when it is organized
    and its grid holds exactly N points; otherwise the PCD is unorganized (WIDTH=N).
    """
    if encoding not in ("ascii", "binary", "binary_compressed"):
        raise ValueError(f"unknown PCD encoding {encoding!r} "
                         "(expected ascii, binary or binary_compressed)")
    points = np.asarray(cloud.points)
    n = len(points)
    if points.shape != (n, 3):
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    arrays = [points[:, j].astype(np.float32) for j in range(3)]
    fields, types = list(_XYZ), [np.float32] * 3
    if cloud.colors is not None:
        c = np.asarray(cloud.colors).astype(np.uint32)
        arrays.append((c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2])
        fields.append("rgb")
        types.append(np.uint32)
    if cloud.labels is not None:
        labels = np.asarray(cloud.labels)
        kind = np.uint32 if n == 0 or labels.min() >= 0 else np.int32
        arrays.append(_fitting(labels, n, kind, "labels").astype(kind))
        fields.append("label")
        types.append(kind)
    from pypcd4 import Encoding, PointCloud

    pc = PointCloud.from_points(arrays, fields, types)
    if cloud.organized and cloud.width * cloud.height == n:
        pc.metadata = pc.metadata.derive(width=cloud.width, height=cloud.height)
    with atomic_output(path) as tmp:
        pc.save(tmp, encoding=Encoding(encoding))
