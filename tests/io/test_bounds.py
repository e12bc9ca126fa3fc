"""No cloud file can make read_cloud allocate more than its bytes warrant (issue 10).

Each hostile file here is a few hundred bytes whose header promises gigabytes; before the
bounds each took 20-60 s and 2-6 GB. Now each is refused at once, with an InputError naming
the file, measured here with tracemalloc (numpy reports its allocations to it).
"""

from __future__ import annotations

import time
import tracemalloc
from pathlib import Path

import numpy as np
import plyfile
import pytest

from topgrasp.errors import InputError
from topgrasp.io import ply as ply_format
from topgrasp.io.clouds import read_cloud, write_cloud
from topgrasp.model import Cloud

PCD_HEAD = (
    "VERSION 0.7\nFIELDS {fields}\nSIZE {size}\nTYPE {type}\nCOUNT {count}\n"
    "WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
)


def pcd(
    path: Path,
    n=1,
    data="ascii",
    count="1 1 1",
    fields="x y z",
    size="4 4 4",
    type="F F F",
    body=b"0 0 0\n",
) -> Path:
    path.write_bytes(
        PCD_HEAD.format(fields=fields, size=size, type=type, count=count, n=n, data=data).encode()
        + body
    )
    return path


def ply(path: Path, header: str, body: bytes = b"") -> Path:
    path.write_bytes(b"ply\n" + header.encode() + b"end_header\n" + body)
    return path


def refused_cheaply(
    path: Path, *fragments: str, seconds: float = 2.0, megabytes: float = 20.0
) -> str:
    """read_cloud(path) raises a one-line InputError naming the file, quickly and without
    allocating more than `megabytes`."""
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(InputError) as info:
            read_cloud(path)
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message, message
    for fragment in fragments:
        assert fragment in message, message
    assert elapsed < seconds, (elapsed, message)
    assert peak < megabytes, (peak, message)
    return message


# ----------------------------------------------------------------------------- PCD


def test_pcd_count_of_a_billion_is_refused_before_naming_the_fields(tmp_path):
    path = pcd(tmp_path / "count.pcd", count="1 1 1000000000")
    assert path.stat().st_size < 300
    refused_cheaply(path, "1000000002 values a point", "at most 65536")


@pytest.mark.parametrize(
    "data,body,fragment",
    [
        (
            "ascii",
            b"0 0 0\n",
            "truncated ascii PCD: header declares 1000000000 points, file holds at most 1",
        ),
        (
            "binary",
            bytes(12),
            "truncated binary PCD: header declares 1000000000 points, file holds 1",
        ),
    ],
)
def test_pcd_points_the_file_cannot_hold_are_refused_at_once(tmp_path, data, body, fragment):
    refused_cheaply(pcd(tmp_path / "n.pcd", n=10**9, data=data, body=body), fragment)


def test_binary_compressed_pcd_claiming_more_than_lzf_can_hold(tmp_path):
    # 10^8 points of 12 bytes "in" 16 compressed bytes: lzf expands 88 times at most
    import struct

    n = 10**8
    body = struct.pack("<II", 16, n * 12) + bytes(16)
    refused_cheaply(
        pcd(tmp_path / "c.pcd", n=n, data="binary_compressed", body=body),
        "16 compressed bytes cannot hold",
    )


@pytest.mark.parametrize(
    "head,fragment",
    [
        (
            "VERSION 0.7\nFIELDS x y z\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
            "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n",
            "two FIELDS lines",
        ),
        (
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nWIDTH 1\n"
            "HEIGHT 1\nPOINTS 1\nDATA ascii\n",
            "two WIDTH lines",
        ),
        (
            "VERSION 0.7\nFIELDS x y z x\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 1\n"
            "HEIGHT 1\nPOINTS 1\nDATA ascii\n",
            "field 'x' appears twice",
        ),
    ],
)
def test_pcd_repeated_lines_and_fields_are_refused(tmp_path, head, fragment):
    path = tmp_path / "r.pcd"
    path.write_bytes(head.encode() + b"0 0 0 0\n")
    refused_cheaply(path, "bad PCD header", fragment)


def test_pcd_fields_are_checked_as_pypcd4_reads_them(tmp_path):
    # found by fuzzing: pypcd4's header pattern stops at the NUL, so it sees "x y z rgb rgb"
    # where split() saw a sixth name "rgb\0A" (a ValueError from numpy, an internal error)
    path = tmp_path / "nul.pcd"
    path.write_bytes(
        b"VERSION 0.7\nFIELDS x y z rgb rgb\x00A label\nSIZE 4 4 4 4 4\n"
        b"TYPE F F F U U\nCOUNT 1 1 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\n"
        b"DATA ascii\n0 0 0 1 2\n"
    )
    refused_cheaply(path, "bad PCD header: field 'rgb' appears twice in FIELDS")


def test_pcd_padding_fields_may_repeat(tmp_path):
    path = pcd(
        tmp_path / "pad.pcd",
        fields="x _ y _ z",
        size="4 1 4 1 4",
        type="F U F U F",
        count="1 1 1 1 1",
        body=b"1 0 2 0 3\n",
    )
    got = read_cloud(path)
    assert got.cloud.points.tolist() == [[1, 2, 3]] and got.columns == {}


# ----------------------------------------------------------------------------- PLY

XYZ = "property float x\nproperty float y\nproperty float z\n"


def test_ply_of_a_hundred_million_vertices_with_a_list_is_refused_at_once(tmp_path):
    path = ply(
        tmp_path / "list.ply",
        "format binary_little_endian 1.0\n"
        f"element vertex 100000000\n{XYZ}property list uchar int extra\n",
        bytes(40),
    )
    assert path.stat().st_size < 200
    refused_cheaply(
        path,
        "truncated binary_little_endian PLY: header declares 100000000 "
        "vertices, file holds at most 3",
    )


@pytest.mark.parametrize(
    "fmt,body,fragment",
    [
        (
            "ascii",
            b"0 0 0\n",
            "truncated ascii PLY: header declares 1000000000 vertices, file holds at most 1",
        ),
        ("binary_big_endian", bytes(30), "header declares 1000000000 vertices, file holds 2"),
    ],
)
def test_ply_vertices_the_file_cannot_hold_are_refused_at_once(tmp_path, fmt, body, fragment):
    path = ply(tmp_path / "v.ply", f"format {fmt} 1.0\nelement vertex 1000000000\n{XYZ}", body)
    refused_cheaply(path, fragment)


def test_ply_faces_after_the_vertices_are_checked_but_not_read(tmp_path):
    vertices = np.zeros(3, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
    faces = np.array([([0, 1, 2],)], dtype=[("vertex_indices", object)])
    path = tmp_path / "mesh.ply"
    plyfile.PlyData(
        [
            plyfile.PlyElement.describe(vertices, "vertex"),
            plyfile.PlyElement.describe(faces, "face"),
        ]
    ).write(str(path))
    assert read_cloud(path).cloud.points.shape == (3, 3)
    data = path.read_bytes().replace(b"element face 1", b"element face 1000000000")
    path.write_bytes(data)
    refused_cheaply(path, "header declares 1000000000 'face' elements, file holds at most 13")


def test_ply_rows_with_lists_are_read_up_to_a_bound(tmp_path, monkeypatch):
    vertices = np.zeros(5, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("l", object)])
    vertices["l"] = [np.zeros(2, "i4")] * 5
    path = tmp_path / "l.ply"
    plyfile.PlyData([plyfile.PlyElement.describe(vertices, "vertex")]).write(str(path))
    assert len(read_cloud(path).cloud) == 5
    monkeypatch.setattr(ply_format, "MAX_LIST_ROWS", 4)
    refused_cheaply(path, "5 vertices with list properties (l)", "at most 4 rows")


def test_ply_header_is_read_up_to_a_bound(tmp_path, monkeypatch):
    path = ply(
        tmp_path / "h.ply",
        "format ascii 1.0\ncomment " + "c" * 5000 + f"\nelement vertex 1\n{XYZ}",
        b"1 2 3\n",
    )
    assert read_cloud(path).comments == ("c" * 5000,)
    monkeypatch.setattr(ply_format, "MAX_TEXT_BYTES", 1000)
    refused_cheaply(path, "PLY header longer than 1000 bytes")


def test_ply_header_lines_any_newline_and_end_header_in_a_comment(tmp_path):
    for newline in ("\n", "\r\n", "\r"):
        text = (
            f"ply{newline}format ascii 1.0{newline}comment end_header{newline}"
            f"element vertex 1{newline}"
            + XYZ.replace("\n", newline)
            + f"end_header{newline}1 2 3{newline}"
        )
        path = tmp_path / "n.ply"
        path.write_bytes(text.encode())
        got = read_cloud(path)
        assert got.cloud.points.tolist() == [[1, 2, 3]] and got.comments == ("end_header",)


def test_ply_negative_count_is_refused(tmp_path):
    refused_cheaply(
        ply(tmp_path / "neg.ply", f"format ascii 1.0\nelement vertex -5\n{XYZ}"), "count -5"
    )


# ----------------------------------------------------------------------------- grid, coordinates


def test_a_grid_far_larger_than_the_points_is_refused(tmp_path):
    path = ply(
        tmp_path / "g.ply",
        "format ascii 1.0\nobj_info width 100000\n"
        f"obj_info height 100000\nelement vertex 1\n{XYZ}property uint index\n",
        b"1 2 3 7\n",
    )
    refused_cheaply(path, "grid 100000x100000", f"at most {2**24} cells")


@pytest.mark.parametrize("value", [1e30, -3e38, 1e7])
def test_absurd_coordinates_are_refused_without_a_warning(tmp_path, value, capfd):
    points = np.zeros((4, 3))
    points[1] = [np.nan, np.nan, np.nan]
    points[2, 1] = value
    path = tmp_path / "far.ply"
    write_cloud(path, Cloud(points=points, index=np.arange(4), width=4, height=1))
    refused_cheaply(path, f"a coordinate of {abs(value):.3g}", "within +-1e+06")
    assert capfd.readouterr().err == ""


def test_coordinates_up_to_the_bound_and_infinite_rows_are_read(tmp_path):
    points = np.array([[1e6, -1e6, 0.5], [np.inf, 0, 0], [0, 0, 1]])
    path = tmp_path / "edge.ply"
    write_cloud(path, Cloud(points=points, index=np.arange(3), width=3, height=1))
    assert np.array_equal(read_cloud(path).cloud.points, points)
