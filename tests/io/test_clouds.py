"""Tests for topgrasp.io.clouds and topgrasp.io.atomic."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import plyfile
import pytest
from pypcd4 import Encoding, PointCloud

from topgrasp.errors import InputError, OutputError
from topgrasp.io.atomic import atomic_output
from topgrasp.io.clouds import CloudFile, read_cloud, write_cloud, write_pcd
from topgrasp.model import Cloud

SHARED = Path(__file__).resolve().parents[2].parent / "shared"
REAL = SHARED / "data" / "real"


# ----------------------------------------------------------------------------- helpers


def make_cloud(
    n: int = 50,
    *,
    colors: bool = True,
    labels: bool = True,
    seed: int = 0,
    width: int = 0,
    height: int = 1,
    nan_rows=(3, 7),
) -> Cloud:
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(n, 3))
    points[[r for r in nan_rows if r < n]] = np.nan
    return Cloud(
        points=points,
        index=np.arange(n, dtype=np.int64),
        colors=rng.integers(0, 256, size=(n, 3), dtype=np.uint8) if colors else None,
        labels=rng.integers(-1, 40, size=n).astype(np.int64) if labels else None,
        width=width or n,
        height=height,
    )


def write_ply_raw(
    path: Path,
    fields: dict[str, np.ndarray],
    *,
    text: bool = False,
    byte_order: str = "<",
    comments=(),
    obj_info=(),
) -> Path:
    """A PLY with exactly the given vertex properties, written by plyfile itself."""
    n = len(next(iter(fields.values())))
    vertex = np.empty(n, dtype=[(k, v.dtype) for k, v in fields.items()])
    for k, v in fields.items():
        vertex[k] = v
    plyfile.PlyData(
        [plyfile.PlyElement.describe(vertex, "vertex")],
        text=text,
        byte_order=byte_order,
        comments=list(comments),
        obj_info=list(obj_info),
    ).write(str(path))
    return path


def write_pcd_raw(
    path: Path,
    arrays,
    fields,
    types,
    *,
    encoding: str = "binary",
    width: int | None = None,
    height: int | None = None,
) -> Path:
    """A PCD with exactly the given fields, written by pypcd4 itself."""
    pc = PointCloud.from_points(arrays, fields, types)
    if width is not None:
        pc.metadata = pc.metadata.derive(width=width, height=height)
    pc.save(path, encoding=Encoding(encoding))
    return path


def xyz(n: int = 10, seed: int = 1) -> list[np.ndarray]:
    return list(np.random.default_rng(seed).normal(size=(3, n)).astype(np.float32))


def compressible(n: int) -> list[np.ndarray]:
    """x y z that lzf can compress (pypcd4 silently writes binary when it cannot)."""
    x = (np.arange(n) // 10).astype(np.float32) * np.float32(0.01)
    return [x, np.zeros(n, np.float32), np.ones(n, np.float32)]


def cut(path: Path, nbytes: int) -> Path:
    """Remove the last `nbytes` bytes of the file."""
    data = path.read_bytes()
    path.write_bytes(data[:-nbytes])
    return path


def assert_input_error(path: Path, *fragments: str) -> str:
    """read_cloud(path) raises one-line InputError starting with the path."""
    with pytest.raises(InputError) as info:
        read_cloud(path)
    message = str(info.value)
    assert message.startswith(str(path) + ": "), message
    assert "\n" not in message and "\r" not in message, message
    for fragment in fragments:
        assert fragment in message, message
    return message


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(
        np.ascontiguousarray(a).view(np.uint64), np.ascontiguousarray(b).view(np.uint64)
    )


# ----------------------------------------------------------------------------- atomic


def test_atomic_output_replaces_target_and_leaves_no_temp(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with atomic_output(target) as tmp:
        assert tmp.parent == tmp_path
        assert tmp.name.startswith(".out.txt.tmp")
        assert tmp.exists() and target.read_text() == "old"
        tmp.write_text("new")
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_atomic_output_failure_keeps_existing_file(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_output(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_atomic_output_failure_creates_nothing(tmp_path):
    with pytest.raises(KeyError):
        with atomic_output(tmp_path / "new.ply"):
            raise KeyError("x")
    assert list(tmp_path.iterdir()) == []


def test_atomic_output_missing_directory_names_it(tmp_path):
    missing = tmp_path / "nope"
    with pytest.raises(OutputError, match="nope") as info:
        with atomic_output(missing / "out.ply"):
            pass
    assert str(missing) in str(info.value) and "does not exist" in str(info.value)
    assert not missing.exists()


def test_atomic_output_file_gets_normal_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        with atomic_output(tmp_path / "out.txt") as tmp:
            tmp.write_text("x")
    finally:
        os.umask(old)
    assert (tmp_path / "out.txt").stat().st_mode & 0o777 == 0o644


# ----------------------------------------------------------------------------- PLY round trip


def test_ply_round_trip_is_exact(tmp_path):
    cloud = make_cloud(200)
    columns = {
        "object": np.arange(200, dtype=np.int32) % 5,
        "intensity": np.linspace(0, 1, 200),
        "inlier": np.arange(200) % 3 == 0,
    }
    doc = json.dumps({"config": {"stage": "crop", "values": list(range(2000))}, "x": "ü"})
    comments = ["made by topgrasp", "", "  indented", doc]
    path = tmp_path / "scene.ply"
    write_cloud(path, cloud, columns=columns, comments=comments)

    got = read_cloud(path)
    assert isinstance(got, CloudFile)
    c = got.cloud
    assert same_bits(c.points, cloud.points)
    assert np.isnan(c.points[3]).all() and np.isnan(c.points[7]).all()
    assert c.points.dtype == np.float64 and c.index.dtype == np.int64
    assert np.array_equal(c.index, cloud.index)
    assert c.colors.dtype == np.uint8 and np.array_equal(c.colors, cloud.colors)
    assert c.labels.dtype == np.int64 and np.array_equal(c.labels, cloud.labels)
    assert (c.width, c.height) == (200, 1)
    assert list(got.columns) == ["object", "intensity", "inlier"]
    for name, values in columns.items():
        assert np.array_equal(got.columns[name], values), name
    assert got.comments == tuple(comments)
    assert json.loads(got.comments[3]) == json.loads(doc)

    s = got.source
    assert s.path == str(path) and s.format == "ply binary_little_endian"
    assert s.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert s.n_points == 200 and (s.width, s.height) == (200, 1)
    # an index that is just 0..N-1 is not written: read_cloud assumes it
    assert s.fields == (
        "x",
        "y",
        "z",
        "red",
        "green",
        "blue",
        "label",
        "object",
        "intensity",
        "inlier",
    )


def test_ply_writes_index_when_not_identity_and_float_coordinates(tmp_path):
    cloud = make_cloud(20, nan_rows=())
    cropped = cloud.take(np.arange(0, 20, 3))
    path = tmp_path / "crop.ply"
    write_cloud(path, cropped, coordinates="float")
    got = read_cloud(path)
    assert "index" in got.source.fields
    assert np.array_equal(got.cloud.index, np.arange(0, 20, 3))
    assert np.array_equal(got.cloud.points, cropped.points.astype(np.float32).astype(np.float64))


def test_ply_round_trip_minimal_cloud(tmp_path):
    cloud = make_cloud(5, colors=False, labels=False, nan_rows=())
    path = tmp_path / "a.ply"
    write_cloud(path, cloud)
    got = read_cloud(path)
    assert same_bits(got.cloud.points, cloud.points)
    assert got.cloud.colors is None and got.cloud.labels is None
    assert got.columns == {} and got.comments == ()


def test_ply_keeps_organized_grid(tmp_path):
    cloud = make_cloud(12, width=4, height=3)
    path = tmp_path / "grid.ply"
    write_cloud(path, cloud)
    assert b"obj_info width 4\nobj_info height 3\n" in path.read_bytes()
    got = read_cloud(path).cloud
    assert (got.width, got.height) == (4, 3) and got.organized


def test_ply_keeps_grid_of_cropped_cloud_through_index(tmp_path):
    full = make_cloud(12, width=4, height=3)
    cropped = full.take(np.array([1, 5, 6, 11]))
    path = tmp_path / "crop.ply"
    write_cloud(path, cropped)
    got = read_cloud(path).cloud
    assert (got.width, got.height) == (4, 3)
    assert np.array_equal(got.index, [1, 5, 6, 11])
    assert same_bits(got.points, cropped.points)


def test_ply_keeps_width_of_cropped_unorganized_cloud(tmp_path):
    cropped = make_cloud(20).take(np.arange(0, 20, 2))
    path = tmp_path / "crop.ply"
    write_cloud(path, cropped)
    got = read_cloud(path).cloud
    assert (got.width, got.height) == (20, 1)
    assert np.array_equal(got.index, np.arange(0, 20, 2))


def test_write_cloud_overwrites_atomically(tmp_path):
    path = tmp_path / "a.ply"
    write_cloud(path, make_cloud(10, seed=1))
    write_cloud(path, make_cloud(30, seed=2))
    assert len(read_cloud(path).cloud) == 30
    assert [p.name for p in tmp_path.iterdir()] == ["a.ply"]


@pytest.mark.parametrize("comment", ["two\nlines", "carriage\rreturn", "trailing ", "café"])
def test_write_cloud_rejects_comments_that_do_not_round_trip(tmp_path, comment):
    path = tmp_path / "a.ply"
    with pytest.raises(ValueError):
        write_cloud(path, make_cloud(5), comments=["fine", comment])
    assert not path.exists()


@pytest.mark.parametrize("name", ["x", "index", "label", "red", "has space", ""])
def test_write_cloud_rejects_bad_column_names(tmp_path, name):
    with pytest.raises(ValueError):
        write_cloud(tmp_path / "a.ply", make_cloud(5), columns={name: np.zeros(5)})


def test_write_cloud_rejects_wrong_column_length(tmp_path):
    with pytest.raises(ValueError, match="shape"):
        write_cloud(tmp_path / "a.ply", make_cloud(5), columns={"obj": np.zeros(4)})


def test_write_cloud_into_missing_directory_is_output_error(tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        write_cloud(tmp_path / "no" / "a.ply", make_cloud(5))


# ----------------------------------------------------------------------------- PLY reading


@pytest.mark.parametrize(
    "text,byte_order,fmt",
    [
        (True, "=", "ply ascii"),
        (False, "<", "ply binary_little_endian"),
        (False, ">", "ply binary_big_endian"),
    ],
)
def test_ply_encodings(tmp_path, text, byte_order, fmt):
    x, y, z = xyz(8)
    rgb = np.arange(24, dtype=np.uint8).reshape(8, 3) * 10
    path = write_ply_raw(
        tmp_path / "e.ply",
        {
            "x": x,
            "y": y,
            "z": z,
            "red": rgb[:, 0],
            "green": rgb[:, 1],
            "blue": rgb[:, 2],
            "alpha": np.full(8, 255, np.uint8),
            "intensity": np.arange(8, dtype=np.float32),
        },
        text=text,
        byte_order=byte_order,
        comments=["hello world"],
    )
    got = read_cloud(path)
    assert got.source.format == fmt
    assert np.array_equal(got.cloud.points, np.stack([x, y, z], axis=1).astype(np.float64))
    assert np.array_equal(got.cloud.colors, rgb)
    assert list(got.columns) == ["intensity"]  # alpha is part of the colour
    assert got.columns["intensity"].dtype.isnative
    assert np.array_equal(got.columns["intensity"], np.arange(8))
    assert got.comments == ("hello world",)
    assert np.array_equal(got.cloud.index, np.arange(8))


def test_ply_index_column_is_honoured(tmp_path):
    x, y, z = xyz(4)
    path = write_ply_raw(
        tmp_path / "i.ply", {"x": x, "y": y, "z": z, "index": np.array([9, 2, 7, 0], np.int32)}
    )
    got = read_cloud(path)
    assert got.cloud.index.dtype == np.int64
    assert np.array_equal(got.cloud.index, [9, 2, 7, 0])
    assert "index" not in got.columns


def test_ply_float_labels_with_nan(tmp_path):
    x, y, z = xyz(3)
    path = write_ply_raw(
        tmp_path / "l.ply", {"x": x, "y": y, "z": z, "label": np.array([1.0, np.nan, 3.0])}
    )
    labels = read_cloud(path).cloud.labels
    assert labels.dtype == np.int64 and labels.tolist() == [1, -1, 3]


def test_uppercase_extension_is_accepted(tmp_path):
    path = tmp_path / "SCENE.PLY"
    write_cloud(path, make_cloud(5))
    assert len(read_cloud(path).cloud) == 5


# ----------------------------------------------------------------------------- PCD


@pytest.mark.parametrize("encoding", ["ascii", "binary", "binary_compressed"])
def test_pcd_round_trip(tmp_path, encoding):
    cloud = make_cloud(12, width=4, height=3, nan_rows=(2,))
    path = tmp_path / f"{encoding}.pcd"
    write_pcd(path, cloud, encoding=encoding)
    got = read_cloud(path)
    c = got.cloud
    assert got.source.format == f"pcd {encoding}"
    assert got.source.fields == ("x", "y", "z", "rgb", "label")
    assert (c.width, c.height) == (4, 3) and (got.source.width, got.source.height) == (4, 3)
    assert np.isnan(c.points[2]).all() and np.isfinite(np.delete(c.points, 2, axis=0)).all()
    want = cloud.points.astype(np.float32).astype(np.float64)
    if encoding == "ascii":  # pypcd4 prints floats with 10 decimals
        assert np.allclose(c.points, want, atol=1e-9, equal_nan=True)
    else:
        assert same_bits(c.points, want)
    assert np.array_equal(c.colors, cloud.colors)
    assert np.array_equal(c.labels, cloud.labels)
    assert np.array_equal(c.index, np.arange(12))
    assert got.comments == () and got.columns == {}


def test_write_pcd_cropped_organized_cloud_is_unorganized(tmp_path):
    cropped = make_cloud(12, width=4, height=3).take(np.arange(5))
    path = tmp_path / "c.pcd"
    write_pcd(path, cropped)
    c = read_cloud(path).cloud
    assert (c.width, c.height) == (5, 1)


def test_write_pcd_rejects_unknown_encoding(tmp_path):
    with pytest.raises(ValueError, match="encoding"):
        write_pcd(tmp_path / "a.pcd", make_cloud(5), encoding="zip")


def test_pcd_rgb_packed_float_decodes(tmp_path):
    rgb = np.array([[255, 0, 0], [0, 128, 0], [1, 2, 3], [250, 251, 252]], np.uint8)
    packed = PointCloud.encode_rgb(rgb)  # float32 bits 0x00RRGGBB, PCL's convention
    path = write_pcd_raw(
        tmp_path / "f.pcd", xyz(4) + [packed], ("x", "y", "z", "rgb"), [np.float32] * 4
    )
    assert np.array_equal(read_cloud(path).cloud.colors, rgb)


@pytest.mark.parametrize(
    "dtype,encoding",
    [
        (np.uint32, "binary"),
        (np.uint32, "ascii"),
        (np.int32, "ascii"),
        (np.int32, "binary_compressed"),
    ],
)
def test_pcd_rgba_packed_integer_decodes(tmp_path, dtype, encoding):
    values = np.array([0xFF102030, 0x80FFFFFF, 0x00000000, 0x7F0A0B0C], np.uint32)
    path = write_pcd_raw(
        tmp_path / "u.pcd",
        xyz(4) + [values.view(dtype)],
        ("x", "y", "z", "rgba"),
        [np.float32] * 3 + [dtype],
        encoding=encoding,
    )
    colors = read_cloud(path).cloud.colors
    assert colors.tolist() == [[0x10, 0x20, 0x30], [255, 255, 255], [0, 0, 0], [10, 11, 12]]


def test_ascii_pcd_rgb_float_written_as_integer_like_pcl(tmp_path):
    # PCL's ascii writer prints a TYPE F rgb as the integer value of its bits.
    path = tmp_path / "pcl.pcd"
    path.write_text(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\n"
        "COUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n"
        "DATA ascii\n"
        f"0.1 0.2 0.3 {0xFF0A0B0C}\n"
        f"nan nan nan {0x00FFFEFD}\n"
    )
    c = read_cloud(path).cloud
    assert c.colors.tolist() == [[10, 11, 12], [255, 254, 253]]
    assert np.isnan(c.points[1]).all()


def test_pcd_label_and_index_and_extra_columns(tmp_path):
    x, y, z = xyz(5)
    label = np.array([0, 1, 20, 21, 30], np.uint32)
    index = np.array([10, 11, 12, 40, 41], np.uint32)
    intensity = np.arange(5, dtype=np.float32)
    path = write_pcd_raw(
        tmp_path / "l.pcd",
        [label, x, y, z, intensity, index],
        ("label", "x", "y", "z", "intensity", "index"),
        [np.uint32, np.float32, np.float32, np.float32, np.float32, np.uint32],
    )
    got = read_cloud(path)
    assert got.cloud.labels.dtype == np.int64 and got.cloud.labels.tolist() == label.tolist()
    assert got.cloud.index.tolist() == index.tolist()
    assert list(got.columns) == ["intensity"]
    assert np.array_equal(got.columns["intensity"], intensity)
    assert got.source.fields == ("label", "x", "y", "z", "intensity", "index")


def test_pcd_columns_survive_ply_round_trip(tmp_path):
    x, y, z = xyz(5)
    first = read_cloud(
        write_pcd_raw(
            tmp_path / "a.pcd",
            [x, y, z, np.arange(5, dtype=np.int16)],
            ("x", "y", "z", "ring"),
            [np.float32] * 3 + [np.int16],
        )
    )
    write_cloud(tmp_path / "b.ply", first.cloud, columns=first.columns)
    second = read_cloud(tmp_path / "b.ply")
    assert np.array_equal(second.columns["ring"], np.arange(5))
    assert same_bits(second.cloud.points, first.cloud.points)


# ----------------------------------------------------------------------------- errors


def test_error_missing_file(tmp_path):
    assert_input_error(tmp_path / "scene.ply", "no such file")


def test_error_directory(tmp_path):
    d = tmp_path / "dir.ply"
    d.mkdir()
    assert_input_error(d, "directory")


def test_error_empty_file(tmp_path):
    for name in ("empty.ply", "empty.pcd"):
        path = tmp_path / name
        path.touch()
        assert_input_error(path, "empty file")


@pytest.mark.parametrize("name", ["scene.xyz", "scene", "scene.ply.gz"])
def test_error_unknown_extension(tmp_path, name):
    path = tmp_path / name
    path.write_text("1 2 3\n")
    assert_input_error(path, ".ply", ".pcd")


@pytest.mark.parametrize(
    "name,content",
    [
        ("text.ply", b"hello world\nthis is not a cloud\n"),
        ("binary.ply", bytes(range(256)) * 20),
        ("header.ply", b"ply\nformat ascii 1.0\nelement vertex three\nend_header\n"),
        ("text.pcd", b"hello world\nthis is not a cloud\n"),
        ("binary.pcd", bytes(range(256)) * 20),
        ("noline.pcd", b"\x00\x01\x02" * 100),
        ("header.pcd", b"VERSION 0.7\nFIELDS x y z\nDATA binary\n"),
        (
            "types.pcd",
            b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nCOUNT 1 1 1\n"
            b"WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
        ),
    ],
)
def test_error_not_a_cloud(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content)
    message = assert_input_error(path)
    assert any(word in message for word in ("not a", "bad", "malformed", "truncated")), message


def test_error_ply_header_cut(tmp_path):
    path = tmp_path / "h.ply"
    path.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n")
    assert_input_error(path, "truncated PLY header")


def test_error_truncated_binary_ply(tmp_path):
    path = tmp_path / "scene.ply"
    write_cloud(path, make_cloud(100, colors=False, labels=False))  # 3*8 bytes a vertex
    cut(path, 24 * 10 + 5)
    assert_input_error(
        path, "truncated binary_little_endian PLY", "header declares 100 vertices", "file holds 89"
    )


def test_error_truncated_big_endian_ply(tmp_path):
    x, y, z = xyz(10)
    path = cut(write_ply_raw(tmp_path / "be.ply", {"x": x, "y": y, "z": z}, byte_order=">"), 12)
    assert_input_error(path, "truncated binary_big_endian PLY", "declares 10", "holds 9")


def test_error_truncated_ascii_ply_at_line(tmp_path):
    x, y, z = xyz(10)
    path = write_ply_raw(tmp_path / "a.ply", {"x": x, "y": y, "z": z}, text=True)
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"".join(lines[:-3]))
    assert_input_error(path, "truncated ascii PLY", "declares 10", "holds 7")


def test_error_truncated_ascii_ply_mid_line(tmp_path):
    x, y, z = xyz(10)
    path = write_ply_raw(tmp_path / "a.ply", {"x": x, "y": y, "z": z}, text=True)
    data = path.read_bytes()
    path.write_bytes(data[: data.rindex(b" ")])  # last row loses its z
    assert_input_error(path, "truncated ascii PLY", "declares 10", "holds 9")


def test_error_truncated_ascii_pcd(tmp_path):
    path = write_pcd_raw(
        tmp_path / "a.pcd", xyz(10), ("x", "y", "z"), [np.float32] * 3, encoding="ascii"
    )
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"".join(lines[:-4]))
    assert_input_error(path, "truncated ascii PCD", "declares 10", "holds 6")
    data = b"".join(lines)
    path.write_bytes(data[: data.rindex(b" ")])
    assert_input_error(path, "truncated ascii PCD", "declares 10", "holds 9")


@pytest.mark.parametrize("nbytes,holds", [(12, 9), (12 * 4, 6), (5, 9)])
def test_error_truncated_binary_pcd(tmp_path, nbytes, holds):
    # Cutting whole points is the case np.frombuffer would silently accept.
    path = cut(
        write_pcd_raw(tmp_path / "b.pcd", xyz(10), ("x", "y", "z"), [np.float32] * 3), nbytes
    )
    assert_input_error(path, "truncated binary PCD", "declares 10", f"holds {holds}")


@pytest.mark.parametrize("nbytes", [1, 40])
def test_error_truncated_binary_compressed_pcd(tmp_path, nbytes):
    path = cut(
        write_pcd_raw(
            tmp_path / "c.pcd",
            compressible(1000),
            ("x", "y", "z"),
            [np.float32] * 3,
            encoding="binary_compressed",
        ),
        nbytes,
    )
    assert_input_error(path, "truncated binary_compressed PCD", "declares 1000")


def test_error_binary_compressed_pcd_cut_before_data(tmp_path):
    path = write_pcd_raw(
        tmp_path / "c.pcd",
        compressible(10),
        ("x", "y", "z"),
        [np.float32] * 3,
        encoding="binary_compressed",
    )
    data = path.read_bytes()
    path.write_bytes(data[: data.index(b"DATA binary_compressed\n") + 26])
    assert_input_error(path, "truncated binary_compressed PCD")


def test_error_corrupt_binary_compressed_pcd(tmp_path):
    path = write_pcd_raw(
        tmp_path / "c.pcd",
        compressible(1000),
        ("x", "y", "z"),
        [np.float32] * 3,
        encoding="binary_compressed",
    )
    data = bytearray(path.read_bytes())
    start = data.index(b"DATA binary_compressed\n") + len(b"DATA binary_compressed\n") + 8
    data[start : start + 64] = bytes([0xFF]) * 64
    path.write_bytes(bytes(data))
    assert_input_error(path, "binary_compressed PCD")


def test_error_missing_xyz(tmp_path):
    x, y, _ = xyz(5)
    ply = write_ply_raw(tmp_path / "m.ply", {"x": x, "y": y, "intensity": x})
    assert_input_error(ply, "missing field(s) z", "x y intensity")
    pcd = write_pcd_raw(tmp_path / "m.pcd", [x, y], ("x", "y"), [np.float32] * 2)
    assert_input_error(pcd, "missing field(s) z")


def test_error_no_vertex_element(tmp_path):
    path = tmp_path / "f.ply"
    face = np.array([(1,)], dtype=[("a", "i4")])
    plyfile.PlyData([plyfile.PlyElement.describe(face, "face")]).write(str(path))
    assert_input_error(path, "no 'vertex' element")


def test_error_zero_points(tmp_path):
    empty = np.empty(0, np.float32)
    ply = write_ply_raw(tmp_path / "z.ply", {"x": empty, "y": empty, "z": empty})
    assert_input_error(ply, "no points")
    pcd = write_pcd_raw(tmp_path / "z.pcd", [empty] * 3, ("x", "y", "z"), [np.float32] * 3)
    assert_input_error(pcd, "no points")


def test_error_no_finite_points(tmp_path):
    cloud = make_cloud(6, nan_rows=range(6))
    write_cloud(tmp_path / "nan.ply", cloud)
    assert_input_error(tmp_path / "nan.ply", "no finite points")
    inf = [
        np.array([np.inf, np.nan, 1.0], np.float32),
        np.ones(3, np.float32),
        np.array([1.0, 1.0, -np.inf], np.float32),
    ]
    pcd = write_pcd_raw(tmp_path / "inf.pcd", inf, ("x", "y", "z"), [np.float32] * 3)
    assert_input_error(pcd, "no finite points")


def test_error_width_height_mismatch(tmp_path):
    path = write_pcd_raw(
        tmp_path / "g.pcd", xyz(10), ("x", "y", "z"), [np.float32] * 3, width=4, height=3
    )
    assert_input_error(path, "WIDTH*HEIGHT", "4*3 = 12", "POINTS = 10")


def test_error_ply_grid_mismatch_without_index(tmp_path):
    x, y, z = xyz(10)
    path = write_ply_raw(
        tmp_path / "g.ply", {"x": x, "y": y, "z": z}, obj_info=["width 4", "height 3"]
    )
    assert_input_error(path, "obj_info grid 4x3")


def test_errors_print_and_warn_nothing(tmp_path, capfd, recwarn):
    cases = []
    path = tmp_path / "t.pcd"
    write_pcd_raw(path, xyz(10), ("x", "y", "z"), [np.float32] * 3, encoding="ascii")
    path.write_bytes(path.read_bytes().split(b"DATA ascii\n")[0] + b"DATA ascii\n")
    cases.append(path)
    cases.append(
        cut(
            write_pcd_raw(
                tmp_path / "c.pcd",
                compressible(100),
                ("x", "y", "z"),
                [np.float32] * 3,
                encoding="binary_compressed",
            ),
            3,
        )
    )
    (tmp_path / "g.ply").write_bytes(b"ply\n\xff\xfe garbage\n")
    cases.append(tmp_path / "g.ply")
    x, y, z = xyz(3)
    cases.append(
        write_ply_raw(
            tmp_path / "l.ply", {"x": x, "y": y, "z": z, "label": np.array([np.nan, np.inf, 1.0])}
        )
    )
    for case in cases[:3]:
        assert_input_error(case)
    read_cloud(cases[3])
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert len(recwarn) == 0, [str(w.message) for w in recwarn]


# ----------------------------------------------------------------------------- speed


# ----------------------------------------------------------------------------- real data


def real(relative: str) -> Path:
    path = REAL / relative
    if not path.exists():
        pytest.skip(f"{path} not available")
    return path


def test_real_mosd_learn0():
    got = read_cloud(real("mosd/learn/boxes/learn0.pcd"))
    c = got.cloud
    assert got.source.format == "pcd binary_compressed"
    assert got.source.fields == ("label", "x", "y", "z", "rgba")
    assert (c.width, c.height) == (640, 480) and len(c) == 640 * 480 and c.organized
    assert c.labels is not None and c.labels.dtype == np.int64
    assert {0, 1}.issubset(set(np.unique(c.labels).tolist()))
    assert (c.labels >= 20).any()
    nan_rows = np.isnan(c.points).any(axis=1)
    assert nan_rows.any() and not nan_rows.all()
    # Label 0 marks the invalid points.
    assert np.all(c.labels[nan_rows] == 0)
    assert c.colors is not None and c.colors.shape == (640 * 480, 3)
    assert got.columns == {}


def test_real_pcl_mug():
    got = read_cloud(real("pcl/table_scene_mug_stereo_textured.pcd"))
    c = got.cloud
    assert len(c) == 307_200 and (c.width, c.height) == (640, 480)
    assert np.isfinite(c.points).all(axis=1).sum() == 209_280
    assert c.colors is not None and c.labels is None
    assert c.colors[np.isfinite(c.points).all(axis=1)].std() > 10  # real texture, not zeros


def test_real_gpd_krylon():
    got = read_cloud(real("gpd/krylon.pcd"))
    c = got.cloud
    assert got.source.format == "pcd ascii"
    assert got.source.fields == ("x", "y", "z", "rgb")
    assert len(c) == 4_467 and (c.width, c.height) == (4_467, 1)
    assert np.isfinite(c.points).all()
    assert c.colors is not None and c.colors.shape == (4_467, 3)
    assert np.allclose(c.points[0], [-0.002724, -0.019454, -0.054271], atol=1e-7)
