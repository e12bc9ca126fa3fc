"""The eval figures: real, non-blank PNGs, and only those the report has data for."""

import copy

import numpy as np
import pytest

from topgrasp.eval.figures import DPI, SIZE, write_figures
from topgrasp.eval.runner import markdown

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_picture(path):
    """A PNG of the figure's size that holds a drawing, not one colour."""
    from matplotlib.image import imread

    assert path.read_bytes()[:8] == PNG_SIGNATURE
    pixels = imread(path)
    assert pixels.shape[:2] == (round(SIZE[1] * DPI), round(SIZE[0] * DPI))
    rgb = np.round(pixels[..., :3] * 255).astype(np.int64) @ np.array([1 << 16, 1 << 8, 1])
    assert len(np.unique(rgb)) > 20  # text, bars, dots in several colours
    drawn = np.mean(rgb != 0xFFFFFF)
    assert 0.02 < drawn < 0.8  # something on the white canvas, which is not filled


def test_a_scored_report_gets_its_three_figures(mixed_report, tmp_path):
    written = write_figures(mixed_report, tmp_path)
    assert [p.name for p in written] == ["scores.png", "categories.png", "stages.png"]
    for path in written:
        assert_picture(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written)
    md = markdown(mixed_report, [p.name for p in written])
    assert "![scores](scores.png)" in md and "![stages](stages.png)" in md


def test_without_scores_only_the_timing_figure(unscored_report, tmp_path):
    assert [p.name for p in write_figures(unscored_report, tmp_path)] == ["stages.png"]
    assert_picture(tmp_path / "stages.png")


def test_a_rerun_without_scores_removes_the_earlier_score_figures(
    mixed_report, unscored_report, tmp_path
):
    write_figures(mixed_report, tmp_path)
    (tmp_path / "notes.png").write_bytes(b"the user's")
    write_figures(unscored_report, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.png", "stages.png"]


def test_nothing_processed_draws_nothing(unscored_report, tmp_path):
    unscored_report["scans"] = unscored_report["failures"]
    assert write_figures(unscored_report, tmp_path) == [] and not list(tmp_path.iterdir())


def test_scans_without_categories_are_one_group(mixed_report, tmp_path):
    doc = copy.deepcopy(mixed_report)
    for row in doc["scans"]:
        row["category"] = ""
    doc["summary"]["per_category"] = {
        "": {**doc["summary"]["per_category"]["world"], "n_scenes": 2}
    }
    for path in write_figures(doc, tmp_path):
        assert_picture(path)


def test_an_unwritable_folder_is_an_output_error(mixed_report, tmp_path):
    from topgrasp.errors import OutputError

    with pytest.raises(OutputError, match="does not exist"):
        write_figures(mixed_report, tmp_path / "missing")
