"""The terminal tables of `topgrasp eval`: a run's scores, and what changed between two runs.

They build rich renderables; the CLI prints them (it is the only place that prints).
"""

from __future__ import annotations

from typing import Any

from rich import box
from rich.table import Table
from rich.text import Text

from topgrasp.eval.compare import TOLERANCE
from topgrasp.eval.runner import overall_scores

#: score key -> column header (two lines keep the tables within 80 columns)
COLUMNS = {"f_measure": "F", "share_f75": "F>0.75", "boundary_f_measure": "bound.\nF",
           "table_iou": "table\nIoU", "grasp_coverage": "grasp\ncover",
           "grasp_validity": "grasp\nvalid"}
#: the headline scores, per category in the tables; precision, recall and the boundary's are
#: in report.md, and the overall change of every score in `compare_tables`
HEADLINE_KEYS = tuple(COLUMNS)
SCANS_SHOWN = 15  # changed scans listed; the rest are counted


def summary_table(report: dict[str, Any]) -> Table:
    """The headline mean scores per category (when there are several) and over all scored
    scans."""
    summary = report["summary"]
    table = Table(title=f"{report['n_scans']} scans, {report['n_scored']} scored, "
                        f"{len(report['failures'])} failed", box=box.SIMPLE_HEAD)
    table.add_column("category")
    table.add_column("scans", justify="right")
    for key in HEADLINE_KEYS:
        table.add_column(COLUMNS[key], justify="right")
    categories = summary.get("per_category", {})
    if len(categories) > 1:
        for name, means in categories.items():
            table.add_row(name or "(top)", str(means["n_scenes"]),
                          *(_number(means.get(key)) for key in HEADLINE_KEYS))
        table.add_section()
    overall = overall_scores(report)
    table.add_row("all", str(summary.get("n_scenes", 0)),
                  *(_number(overall[key]) for key in HEADLINE_KEYS), style="bold")
    return table


def compare_tables(diff: dict[str, Any], name_a: str, name_b: str) -> list:
    """The `compare` dict as notes, tables of score changes and changed scans, and lines."""
    out: list = [Text(f"A = {name_a}\nB = {name_b}", style="dim")]
    if not diff["same_dataset"]:
        out.append(Text(f"note: different data sets: A {diff['datasets']['a']}, "
                        f"B {diff['datasets']['b']}", style="yellow"))
    if diff["config"]:
        out.append(Text("note: the configs differ: " + ", ".join(
            f"{key} {v['a']!r} → {v['b']!r}" for key, v in diff["config"].items()),
            style="yellow"))
    overall = Table(title="overall", box=box.SIMPLE_HEAD)
    for header in ("score", "A", "B", "change"):
        overall.add_column(header, justify="left" if header == "score" else "right")
    for key, d in diff["overall"].items():
        if key != "n_scenes":
            overall.add_row(key, _number(d["a"]), _number(d["b"]), _delta(d["delta"]))
    n = diff["overall"]["n_scenes"]
    overall.add_row("scored scans", str(n["a"] or 0), str(n["b"] or 0), _delta(n["delta"], 0))
    out.append(overall)
    if len(diff["per_category"]) > 1:
        out.append(_category_table(diff["per_category"]))
    if diff["scans"]:
        out.append(_scans_table(diff["scans"]))
    else:
        out.append(Text("no scan's F-measure, grasp coverage, validity or grasp count changed"))
    for title, rows in (("new failures", diff["new_failures"]), ("fixed", diff["fixed"])):
        style = "red" if title == "new failures" else "green"
        out += [Text(f"{title}: {r['path']}: {r['error']}", style=style) for r in rows]
    for side in ("a", "b"):
        if diff[f"only_in_{side}"]:
            out.append(Text(f"only in {side.upper()} ({len(diff[f'only_in_{side}'])}): "
                            + ", ".join(diff[f"only_in_{side}"])))
    out.append(_timing(diff["timing"]))
    return out


def _category_table(per_category: dict) -> Table:
    table = Table(title="per category, change B - A", box=box.SIMPLE_HEAD)
    table.add_column("category")
    table.add_column("scans", justify="right")
    for key in HEADLINE_KEYS:
        table.add_column(COLUMNS[key], justify="right")
    for name, d in per_category.items():
        scans = f"{d['n_scenes']['a'] or 0} → {d['n_scenes']['b'] or 0}"
        table.add_row(name or "(top)", scans, *(_delta(d[key]["delta"]) for key in HEADLINE_KEYS))
    return table


def _scans_table(scans: list[dict]) -> Table:
    table = Table(title=f"{len(scans)} scans changed, largest change first", box=box.SIMPLE_HEAD,
                  caption=f"and {len(scans) - SCANS_SHOWN} more" if len(scans) > SCANS_SHOWN
                  else None)
    table.add_column("scan", overflow="fold")
    for header in (COLUMNS["f_measure"], COLUMNS["grasp_coverage"], COLUMNS["grasp_validity"],
                   "grasps"):
        table.add_column(header, justify="right", no_wrap=True)
    for scan in scans[:SCANS_SHOWN]:
        table.add_row(scan["path"], *(_before_after(scan["changes"][key], digits)
                                      for key, digits in (("f_measure", 3), ("grasp_coverage", 2),
                                                          ("grasp_validity", 2), ("n_grasps", 0))))
    return table


def _timing(timing: dict) -> Text:
    if timing["ratio"] is None:
        return Text("time per scan: no scan processed in one of the runs", style="dim")
    text = Text(f"median time per scan: {timing['a'] * 1000:.0f} ms → "
                f"{timing['b'] * 1000:.0f} ms ")
    # slower is worse: the colour follows minus the change
    return text.append(f"(x {timing['ratio']:.2f})", style=_style(1 - timing["ratio"]))


def _number(value) -> str:
    return "-" if value is None else f"{value:.3f}"


def _style(change: float | None) -> str:
    if change is None or abs(change) <= TOLERANCE:
        return "dim"
    return "green" if change > 0 else "red"


def _delta(change: float | None, digits: int = 3) -> Text:
    if change is None:
        return Text("-", style="dim")
    if abs(change) <= TOLERANCE:
        return Text("0", style="dim")
    shown = f"{change:+.{digits}f}"
    if float(shown) == 0:  # a change too small for `digits`: still say which way
        shown = f"{change:+.0e}"
    return Text(shown, style=_style(change))


def _before_after(d: dict, digits: int) -> Text:
    """"a → b", with one digit more where `digits` would show a change as no change."""
    def fmt(value, digits=digits):
        return "-" if value is None else f"{value:.{digits}f}"

    if d["delta"] is not None and abs(d["delta"]) <= TOLERANCE:
        return Text(fmt(d["b"]), style="dim")
    more = digits + (fmt(d["a"]) == fmt(d["b"]))
    return Text(f"{fmt(d['a'], more)} → {fmt(d['b'], more)}", style=_style(d["delta"]))
