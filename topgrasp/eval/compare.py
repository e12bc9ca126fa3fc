"""What changed between two eval reports (`topgrasp eval --compare A B`): scores, scans,
failures, time, and the configs and data sets behind them. `compare` is pure: reports in,
one dict out (A is "before", B "after").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from topgrasp.eval.runner import SCORE_KEYS, overall_scores

#: per scan, what is compared: three scores, the grasp count of the row itself, and the
#: noise-stability check's share of stable top grasps (None in a run without the check)
SCAN_KEYS = ("f_measure", "grasp_coverage", "grasp_validity", "n_grasps", "stable_share")
#: the noise-stability check's totals compared (eval/stability.py)
STABILITY_KEYS = ("share", "median_mm", "median_deg", "n_pairs", "n_lost")
#: a smaller difference is floating-point noise (e.g. a sum taken in another order)
TOLERANCE = 1e-9


def compare(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """The changes from report `a` to report `b`.

    overall, per_category[name]: {key: {"a", "b", "delta"}} for every score key and n_scenes
        (None where a report lacks it, e.g. a category only one of them has);
    stability: {key: {"a", "b", "delta"}} for STABILITY_KEYS, the noise-stability totals
        (None where a run had no such check);
    only_in_a, only_in_b: scan paths; scans: the scans in both whose f_measure,
        grasp_coverage, grasp_validity, n_grasps or stable_share changed, each {"path",
        "category", "changes": {key: {"a", "b", "delta"}} for all of SCAN_KEYS}, largest score
        change first;
    new_failures, fixed: [{"path", "error"}] of scans in both that fail in b but not in a,
        and the reverse (with a's error);
    timing: median seconds per processed scan in a and b, and their ratio b / a;
    config: {dotted key: {"a", "b"}} where the resolved configs differ;
    datasets: {"a", "b"} folders, and same_dataset.
    """
    rows_a, rows_b = _by_path(a), _by_path(b)
    common = [path for path in rows_a if path in rows_b]
    keys = SCORE_KEYS + ("n_scenes",)
    overall_a = {**overall_scores(a), "n_scenes": a["summary"].get("n_scenes")}
    overall_b = {**overall_scores(b), "n_scenes": b["summary"].get("n_scenes")}
    categories_a = a["summary"].get("per_category", {})
    categories_b = b["summary"].get("per_category", {})
    changed = [
        {
            "path": path,
            "category": rows_b[path]["category"],
            "changes": _deltas(_scan_values(rows_a[path]), _scan_values(rows_b[path]), SCAN_KEYS),
        }
        for path in common
        if "error" not in rows_a[path] and "error" not in rows_b[path]
    ]
    changed = sorted(
        (c for c in changed if any(map(_differs, c["changes"].values()))), key=_largest_first
    )
    median_a, median_b = _median_seconds(a), _median_seconds(b)
    return {
        "overall": _deltas(overall_a, overall_b, keys),
        "stability": _deltas(a.get("stability") or {}, b.get("stability") or {}, STABILITY_KEYS),
        "per_category": {
            name: _deltas(categories_a.get(name, {}), categories_b.get(name, {}), keys)
            for name in sorted(set(categories_a) | set(categories_b))
        },
        "only_in_a": sorted(set(rows_a) - set(rows_b)),
        "only_in_b": sorted(set(rows_b) - set(rows_a)),
        "scans": changed,
        "new_failures": [
            {"path": p, "error": rows_b[p]["error"]}
            for p in common
            if "error" in rows_b[p] and "error" not in rows_a[p]
        ],
        "fixed": [
            {"path": p, "error": rows_a[p]["error"]}
            for p in common
            if "error" in rows_a[p] and "error" not in rows_b[p]
        ],
        "timing": {
            "a": median_a,
            "b": median_b,
            "ratio": median_b / median_a if (median_a and median_b is not None) else None,
        },
        "config": _config_differences(a["config"], b["config"]),
        "datasets": {"a": a["dataset"], "b": b["dataset"]},
        "same_dataset": a["dataset"] == b["dataset"],
    }


def _by_path(report) -> dict[str, dict]:
    return {row["path"]: row for row in report["scans"]}


def _scan_values(row) -> dict[str, Any]:
    scores = row.get("scores", {})  # an unlabelled scan has its grasp count only
    return {
        "f_measure": scores.get("f_measure"),
        "grasp_coverage": scores.get("grasp_coverage"),
        "grasp_validity": scores.get("grasp_validity"),
        "n_grasps": row["n_grasps"],
        "stable_share": row.get("stability", {}).get("share"),
    }


def _deltas(a: dict, b: dict, keys) -> dict[str, dict]:
    return {
        key: {
            "a": a.get(key),
            "b": b.get(key),
            "delta": None if a.get(key) is None or b.get(key) is None else b[key] - a[key],
        }
        for key in keys
    }


def _largest_first(change: dict):
    """Sort key: the largest score change, then the largest grasp count change."""
    d = change["changes"]
    score = max(abs(d[key]["delta"] or 0) for key in SCAN_KEYS if key != "n_grasps")
    return -score, -abs(d["n_grasps"]["delta"] or 0), change["path"]


def _differs(d: dict) -> bool:
    """A value that changed, appeared or disappeared."""
    return abs(d["delta"]) > TOLERANCE if d["delta"] is not None else d["a"] != d["b"]


def _median_seconds(report) -> float | None:
    seconds = [row["seconds"] for row in report["scans"] if "seconds" in row]
    return float(np.median(seconds)) if seconds else None


def _config_differences(a: dict, b: dict, prefix: str = "") -> dict[str, dict]:
    """{dotted key: {"a", "b"}} for the leaves that differ (None where absent)."""
    out = {}
    for key in sorted(set(a) | set(b), key=str):
        va, vb = a.get(key), b.get(key)
        if isinstance(va, dict) and isinstance(vb, dict):
            out.update(_config_differences(va, vb, f"{prefix}{key}."))
        elif va != vb:
            out[f"{prefix}{key}"] = {"a": va, "b": vb}
    return out
