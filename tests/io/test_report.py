"""The Markdown quality report (io/report.py): a line per grasp, and per object without one,
with the metrics the grasps carry."""

from __future__ import annotations

import copy

import pytest

from topgrasp.io.report import (
    HEADLINE_METRICS,
    RANKING,
    SEED_METRICS,
    fmt,
    has_learned,
    headline_metrics,
    markdown,
    metric_names,
    summary_rows,
)


def _table(text):
    return [line for line in text.splitlines() if line.startswith("| ")]


def test_the_report_heads_with_the_file_its_points_and_counts(antipodal):
    _, _, doc = antipodal
    lines = markdown(doc).splitlines()
    assert lines[0] == f"# topgrasp quality report: {doc['input']['path']}"
    assert f"- status: {doc['status']}" in lines
    assert (
        f"- points: {doc['input']['n_points']} in the file, {doc['n_points']} after filtering"
    ) in lines
    n_grasps = sum(len(o["grasps"]) for o in doc["objects"])
    assert f"- objects: {len(doc['objects'])}, grasps: {n_grasps}" in lines
    assert any(line.startswith("- time: ") and "table " in line for line in lines)


def test_one_row_per_grasp_and_per_object_without_one(antipodal):
    _, _, doc = antipodal
    header, *rows = _table(markdown(doc))
    assert header.split(" | ")[:4] == ["| object", "points", "top height", "grasp"]
    for name in metric_names(doc):
        assert f" {name} " in header
    expected = sum(max(len(o["grasps"]), 1) for o in doc["objects"])
    assert len(rows) == expected == len(summary_rows(doc))
    without = [o for o in doc["objects"] if not o["grasps"]]
    assert without  # the seed world's bowl is wider than the gripper opens
    assert any(r.endswith(f"| {without[0]['status']} |") and "| - |" in r for r in rows)


def test_summary_rows_carry_each_grasps_values(antipodal):
    _, _, doc = antipodal
    rows = [r for r in summary_rows(doc) if r["grasp"] is not None]
    grasps = [g for o in doc["objects"] for g in o["grasps"]]
    assert [r["width"] for r in rows] == pytest.approx([g["width"] for g in grasps])
    assert [r["metrics"] for r in rows] == [g["metrics"] for g in grasps]
    assert all(r["learned_deg"] is None for r in rows)


def test_the_ranking_is_explained_for_antipodal_grasps_only(antipodal, seed_grasps):
    assert RANKING in markdown(antipodal[2])
    assert RANKING not in markdown(seed_grasps[2])


def test_headline_metrics_are_the_reports_own_for_its_seed_grasps(antipodal, seed_grasps):
    assert headline_metrics(antipodal[2]) == list(HEADLINE_METRICS)
    assert headline_metrics(seed_grasps[2]) == list(SEED_METRICS)


def test_a_learned_closing_gets_a_column(antipodal):
    doc = copy.deepcopy(antipodal[2])
    assert not has_learned(doc)
    grasp = next(g for o in doc["objects"] for g in o["grasps"])
    grasp["learned"] = {"angle_to_geometric_deg": 12.25}
    assert has_learned(doc)
    text = markdown(doc)
    assert "learned closing (deg)" in _table(text)[0]
    assert sum("| 12.2 |" in row or "| 12.3 |" in row for row in _table(text)) == 1


def test_values_are_written_for_reading():
    assert fmt(None) == "-"
    assert fmt(0.123456) == "0.1235"
    assert fmt(0.5, 1) == "0.5"
    assert fmt([0.1, -0.25, 1.0]) == "(0.100, -0.250, 1.000)"
    assert fmt(3) == "3"
