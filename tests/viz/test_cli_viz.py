"""`topgrasp detect --viz` and `topgrasp view`: what they write, and their one-line errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import matplotlib.image
import pytest

from tests.test_cli import assert_fails, cli
from topgrasp.viz.figure import DPI, SIZE

SAMPLES = Path(__file__).resolve().parents[2] / "data" / "samples"
SEED_WORLD = SAMPLES / "seed_world.ply"
BANANA = SAMPLES / "seed_world_banana.ply"
PRECIOUS = b"what the user had before the run\n"
PNG_SHAPE = (round(SIZE[1] * DPI), round(SIZE[0] * DPI))


def assert_png(path: Path) -> None:
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert matplotlib.image.imread(path).shape[:2] == PNG_SHAPE


@pytest.fixture(scope="module")
def detected(tmp_path_factory):
    """`detect data/samples/seed_world.ply -o seed_world.json --viz seed_world.png`, once."""
    folder = tmp_path_factory.mktemp("viz")
    result = cli(
        "detect", SEED_WORLD, "-o", folder / "seed_world.json", "--viz", folder / "seed_world.png"
    )
    return result, folder


def test_detect_viz_png(detected):
    result, folder = detected
    assert result.exit_code == 0, result.stderr
    assert f"wrote {folder / 'seed_world.png'}" in result.stdout
    assert_png(folder / "seed_world.png")
    assert (folder / "seed_world.json").is_file()


def test_detect_viz_html(tmp_path):
    out = tmp_path / "scene.html"
    result = cli("detect", SEED_WORLD, "-o", tmp_path / "scene.json", "--viz", out, "-q")
    assert result.exit_code == 0, result.stderr
    assert result.stdout == ""
    doc = json.loads((tmp_path / "scene.json").read_text())
    text = out.read_text()
    assert text.lstrip().lower().startswith("<!doctype html>")
    assert all(f'"name":"object {o["id"]}"' in text for o in doc["objects"])


def test_view_draws_the_json_beside_it(detected, tmp_path):
    _, folder = detected
    result_json = tmp_path / "seed_world.grasps.json"
    shutil.copy(folder / "seed_world.json", result_json)
    result = cli("view", result_json)
    assert result.exit_code == 0, result.stderr
    assert result.stdout.strip() == f"wrote {tmp_path / 'seed_world.grasps.png'}"
    assert_png(tmp_path / "seed_world.grasps.png")
    # The same document and cloud make the same picture as detect --viz drew.
    assert (tmp_path / "seed_world.grasps.png").read_bytes() == (
        folder / "seed_world.png"
    ).read_bytes()


def test_view_html(detected, tmp_path):
    _, folder = detected
    result = cli("view", folder / "seed_world.json", "-o", tmp_path / "v.html")
    assert result.exit_code == 0, result.stderr
    assert '"name":"object 0"' in (tmp_path / "v.html").read_text()


def test_view_finds_a_relative_cloud_beside_the_json(tmp_path, monkeypatch):
    made = tmp_path / "made"
    made.mkdir()
    shutil.copy(SEED_WORLD, made / "scan.ply")
    monkeypatch.chdir(made)
    assert cli("detect", "scan.ply", "-o", "scan.json", "-q").exit_code == 0
    moved = tmp_path / "moved"
    shutil.move(made, moved)  # the JSON says "scan.ply": not in the working directory now
    monkeypatch.chdir(tmp_path)
    result = cli("view", moved / "scan.json")
    assert result.exit_code == 0, result.stderr
    assert_png(moved / "scan.png")


def test_view_with_the_cloud_moved_needs_cloud(detected, tmp_path):
    _, folder = detected
    doc = json.loads((folder / "seed_world.json").read_text())
    doc["input"]["path"] = "gone/seed_world.ply"
    (tmp_path / "r.json").write_text(json.dumps(doc))
    assert_fails(cli("view", tmp_path / "r.json"), 1, "r.json", "gone/seed_world.ply", "--cloud")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]
    shutil.copy(SEED_WORLD, tmp_path / "renamed.ply")
    result = cli("view", tmp_path / "r.json", "--cloud", tmp_path / "renamed.ply")
    assert result.exit_code == 0, result.stderr
    assert_png(tmp_path / "r.png")


def test_view_refuses_a_cloud_with_another_sha256(detected, tmp_path):
    _, folder = detected
    out = tmp_path / "out.png"
    out.write_bytes(PRECIOUS)
    assert_fails(
        cli("view", folder / "seed_world.json", "--cloud", BANANA, "-o", out),
        1,
        "seed_world_banana.ply",
        "not the cloud",
        "sha256",
    )
    assert out.read_bytes() == PRECIOUS
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


@pytest.mark.parametrize(
    "text, words",
    [
        ("{", ["not valid JSON"]),
        ('{"schema": "topgrasp.eval_report"}', ["not a topgrasp.grasps document"]),
        (
            '{"schema": "topgrasp.grasps", "version": 1}',
            ["not a valid topgrasp.grasps document", "required"],
        ),
    ],
)
def test_view_of_a_file_that_is_not_a_grasps_json(tmp_path, text, words):
    (tmp_path / "bad.json").write_text(text)
    assert_fails(cli("view", tmp_path / "bad.json"), 1, "bad.json", *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]


def test_view_of_a_document_without_rows(detected, tmp_path):
    _, folder = detected
    doc = json.loads((folder / "seed_world.json").read_text())
    del doc["objects"][1]["rows"]
    (tmp_path / "old.json").write_text(json.dumps(doc))
    assert_fails(cli("view", tmp_path / "old.json"), 1, "old.json", "objects/1", "'rows'")


def test_view_bad_suffix_exits_2(detected, tmp_path):
    _, folder = detected
    assert_fails(
        cli("view", folder / "seed_world.json", "-o", tmp_path / "v.jpg"),
        2,
        "--output",
        "v.jpg",
        ".png",
        ".html",
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "viz, words",
    [
        ("out.jpg", ["--viz", "out.jpg", ".png", ".html"]),
        ("/dev/null/out.png", ["--viz", "/dev/null", "not a directory"]),  # cannot be made
        ("out.json", ["--viz", "out.json", ".png"]),
    ],
)
def test_detect_bad_viz_exits_2_before_running(tmp_path, viz, words):
    assert_fails(
        cli("detect", SEED_WORLD, "-o", tmp_path / "out.json", "--viz", tmp_path / viz), 2, *words
    )
    assert list(tmp_path.iterdir()) == []


def test_detect_viz_onto_its_own_json_exits_2(tmp_path):
    assert_fails(
        cli("detect", SEED_WORLD, "-o", tmp_path / "x.png", "--viz", tmp_path / "x.png"),
        2,
        "--viz",
        "x.png",
        "grasps JSON",
    )
    assert list(tmp_path.iterdir()) == []


def test_detect_several_scenes_with_viz_exits_2(tmp_path):
    assert_fails(
        cli("detect", SEED_WORLD, BANANA, "-o", tmp_path, "--viz", tmp_path / "v.png"),
        2,
        "--viz",
        "one scene",
        "got 2",
    )
    assert list(tmp_path.iterdir()) == []


def test_view_of_a_grid_listing_only_its_valid_points(tmp_path):
    """The learning samples store a 448 x 252 grid without its NaN points (an `index`
    column); the picture places each point at its grid row."""
    scan = SAMPLES / "grasp_labels" / "scene_00.ply"
    result = cli("detect", scan, "-o", tmp_path / "scene.json", "-q")
    assert result.exit_code in (0, 3), result.stderr
    viewed = cli("view", tmp_path / "scene.json", "--cloud", scan, "-o", tmp_path / "s.png")
    assert viewed.exit_code == 0, viewed.stderr
    assert_png(tmp_path / "s.png")
