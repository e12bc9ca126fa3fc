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
from topgrasp.eval.stability import STABLE_DEG, STABLE_MM
from topgrasp.options import yaml_value

#: score key -> column header (two lines keep the tables within 80 columns)
COLUMNS = {
    "f_measure": "F",
    "share_f75": "F>0.75",
    "boundary_f_measure": "bound.\nF",
    "table_iou": "table\nIoU",
    "grasp_coverage": "grasp\ncover",
    "grasp_validity": "grasp\nvalid",
}
#: the headline scores, per category in the tables; precision, recall and the boundary's are
#: in report.md, and the overall change of every score in `compare_tables`
HEADLINE_KEYS = tuple(COLUMNS)
SCANS_SHOWN = 15  # changed scans listed; the rest are counted
STABLE_COLUMN = "stable\nshare"  # the noise-stability check's share of stable top grasps


def summary_table(report: dict[str, Any]) -> Table:
    """The headline mean scores per category (when there are several) and over all scored
    scans; with a noise-stability check also its stable share (over every processed scan,
    labelled or not)."""
    summary = report["summary"]
    stability = report.get("stability")
    table = Table(
        title=f"{report['n_scans']} scans, {report['n_scored']} scored, "
        f"{len(report['failures'])} failed",
        box=box.SIMPLE_HEAD,
    )
    table.add_column("category", overflow="fold")  # a narrow terminal folds names, never
    table.add_column("scans", justify="right", no_wrap=True)  # cuts a name or a number
    for key in HEADLINE_KEYS:
        table.add_column(COLUMNS[key], justify="right", no_wrap=True)
    if stability:
        table.add_column(STABLE_COLUMN, justify="right", no_wrap=True)

    def stable(part):
        return (_number(part.get("share")),) if stability else ()

    categories = summary.get("per_category", {})
    stable_categories = stability["per_category"] if stability else {}
    names = sorted(set(categories) | set(stable_categories))
    if len(names) > 1:
        for name in names:
            means = categories.get(name, {})
            table.add_row(
                name or "(top)",
                str(means.get("n_scenes", 0)),
                *(_number(means.get(key)) for key in HEADLINE_KEYS),
                *stable(stable_categories.get(name, {})),
            )
        table.add_section()
    overall = overall_scores(report)
    table.add_row(
        "all",
        str(summary.get("n_scenes", 0)),
        *(_number(overall[key]) for key in HEADLINE_KEYS),
        *stable(stability or {}),
        style="bold",
    )
    return table


def stability_lines(report: dict[str, Any]) -> list:
    """With a noise-stability check: one line of its totals, and the scans with top grasps,
    least stable first (at most SCANS_SHOWN); nothing without one."""
    stability = report.get("stability")
    if not stability:
        return []
    out = [
        Text(
            f"noise stability ({stability['sigma'] * 1000:g} mm along the rays, "
            f"{stability['seeds']} seeds): "
            + _tally(stability)
            + f" (stable: within {STABLE_MM:g} mm and {STABLE_DEG:g} degrees)"
        )
    ]
    rows = sorted(
        (r for r in report["scans"] if r.get("stability", {}).get("n_pairs")),
        key=lambda r: (r["stability"]["share"], r["path"]),
    )
    if not rows:
        return out
    table = Table(
        title="top grasps under noise, least stable first",
        box=box.SIMPLE_HEAD,
        caption=f"and {len(rows) - SCANS_SHOWN} more" if len(rows) > SCANS_SHOWN else None,
    )
    table.add_column("scan", overflow="fold")
    for header in ("grasps", "stable", "share", "median\nmm", "median\ndeg", "lost"):
        table.add_column(header, justify="right", no_wrap=True)
    for r in rows[:SCANS_SHOWN]:
        s = r["stability"]
        table.add_row(
            r["path"],
            str(s["n_grasps"]),
            f"{s['n_stable']}/{s['n_pairs']}",
            _number(s["share"]),
            _number(s["median_mm"], 1),
            _number(s["median_deg"], 1),
            str(s["n_lost"]),
        )
    return out + [table]


def sim_table(report: dict[str, Any]) -> list:
    """With --simulate: the simulated success of the top-1 grasps and of all, per object
    kind, and why the others failed; nothing without it."""
    sim = report.get("sim")
    if not sim:
        return []
    summary = sim["summary"]
    table = Table(title="grasps tried in the simulator (close, lift, shake)", box=box.SIMPLE_HEAD)
    table.add_column("kind")
    for header in ("top-1\nheld", "top-1\nshare", "all\nheld", "all\nshare"):
        table.add_column(header, justify="right", no_wrap=True)
    for name, part in [*summary["kinds"].items(), ("all", summary)]:
        top1, every = part["top1"], part["all"]
        table.add_row(
            name,
            f"{top1['held']}/{top1['n']}",
            _number(top1["success"]),
            f"{every['held']}/{every['n']}",
            _number(every["success"]),
        )
    reasons = ", ".join(f"{k} {n}" for k, n in summary["reasons"].items() if n)
    return [table, Text(f"failed: {reasons or 'none'}")]


def _tally(part: dict) -> str:
    """ "36 of 39 top grasps stable (0.923), median 1.8 mm and 1.2 degrees, 0 lost"."""
    if not part.get("n_pairs"):
        return "no top grasp to follow"
    text = f"{part['n_stable']} of {part['n_pairs']} top grasps stable ({part['share']:.3f})"
    if part["median_mm"] is not None:
        text += f", median {part['median_mm']:.1f} mm and {part['median_deg']:.1f} degrees"
    return text + f", {part['n_lost']} lost"


def compare_tables(diff: dict[str, Any], name_a: str, name_b: str) -> list:
    """The `compare` dict as notes, tables of score changes and changed scans, and lines."""
    out: list = [Text(f"A = {name_a}\nB = {name_b}", style="dim")]
    if not diff["same_dataset"]:
        out.append(
            Text(
                f"note: different data sets: A {diff['datasets']['a']}, B {diff['datasets']['b']}",
                style="yellow",
            )
        )
    if diff["config"]:
        out.append(
            Text(
                "note: the configs differ: "
                + ", ".join(
                    f"{key} {yaml_value(v['a'])} → {yaml_value(v['b'])}"
                    for key, v in diff["config"].items()
                ),
                style="yellow",
            )
        )
    overall = Table(title="overall", box=box.SIMPLE_HEAD)
    for header in ("score", "A", "B", "change"):
        overall.add_column(
            header,
            justify="left" if header == "score" else "right",
            overflow="fold",
            no_wrap=header != "score",
        )
    for key, d in diff["overall"].items():
        if key != "n_scenes":
            overall.add_row(key, _number(d["a"]), _number(d["b"]), _delta(d["delta"]))
    n = diff["overall"]["n_scenes"]
    overall.add_row("scored scans", str(n["a"] or 0), str(n["b"] or 0), _delta(n["delta"], 0))
    stability = diff.get("stability", {})
    if any(d["a"] is not None or d["b"] is not None for d in stability.values()):
        overall.add_section()
        for key, label, digits, better in (
            ("share", "stable share", 3, 1),
            ("median_mm", "median moved, mm", 1, -1),
            ("median_deg", "median turned, deg", 1, -1),
            ("n_lost", "lost top grasps", 0, -1),
        ):
            d = stability[key]
            overall.add_row(
                label,
                _number(d["a"], digits),
                _number(d["b"], digits),
                _delta(d["delta"], digits, better),
            )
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
            out.append(
                Text(
                    f"only in {side.upper()} ({len(diff[f'only_in_{side}'])}): "
                    + ", ".join(diff[f"only_in_{side}"])
                )
            )
    out.append(_timing(diff["timing"]))
    return out


def _category_table(per_category: dict) -> Table:
    table = Table(title="per category, change B - A", box=box.SIMPLE_HEAD)
    table.add_column("category", overflow="fold")  # a narrow terminal folds names, never
    table.add_column("scans", justify="right", no_wrap=True)  # cuts a name or a number
    for key in HEADLINE_KEYS:
        table.add_column(COLUMNS[key], justify="right", no_wrap=True)
    for name, d in per_category.items():
        scans = f"{d['n_scenes']['a'] or 0} → {d['n_scenes']['b'] or 0}"
        table.add_row(name or "(top)", scans, *(_delta(d[key]["delta"]) for key in HEADLINE_KEYS))
    return table


def _scans_table(scans: list[dict]) -> Table:
    table = Table(
        title=f"{len(scans)} scans changed, largest change first",
        box=box.SIMPLE_HEAD,
        caption=f"and {len(scans) - SCANS_SHOWN} more" if len(scans) > SCANS_SHOWN else None,
    )
    table.add_column("scan", overflow="fold")
    columns = [("f_measure", 3), ("grasp_coverage", 2), ("grasp_validity", 2), ("n_grasps", 0)]
    if any(
        scan["changes"]["stable_share"]["a"] is not None
        or scan["changes"]["stable_share"]["b"] is not None
        for scan in scans
    ):
        columns.append(("stable_share", 2))
    for key, _ in columns:
        header = {"n_grasps": "grasps", "stable_share": STABLE_COLUMN}.get(key) or COLUMNS[key]
        table.add_column(header, justify="right", no_wrap=True)
    for scan in scans[:SCANS_SHOWN]:
        table.add_row(
            scan["path"], *(_before_after(scan["changes"][key], digits) for key, digits in columns)
        )
    return table


def _timing(timing: dict) -> Text:
    if timing["ratio"] is None:
        return Text("time per scan: no scan processed in one of the runs", style="dim")
    text = Text(f"median time per scan: {timing['a'] * 1000:.0f} ms → {timing['b'] * 1000:.0f} ms ")
    # slower is worse: the colour follows minus the change
    return text.append(f"(x {timing['ratio']:.2f})", style=_style(1 - timing["ratio"]))


def _number(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _style(change: float | None) -> str:
    if change is None or abs(change) <= TOLERANCE:
        return "dim"
    return "green" if change > 0 else "red"


def _delta(change: float | None, digits: int = 3, better: int = 1) -> Text:
    """The change, green when it is for the better (`better` -1: lower is better)."""
    if change is None:
        return Text("-", style="dim")
    if abs(change) <= TOLERANCE:
        return Text("0", style="dim")
    shown = f"{change:+.{digits}f}"
    if float(shown) == 0:  # a change too small for `digits`: still say which way
        shown = f"{change:+.0e}"
    return Text(shown, style=_style(better * change))


def _before_after(d: dict, digits: int) -> Text:
    """ "a → b", with one digit more where `digits` would show a change as no change."""

    def fmt(value, digits=digits):
        return "-" if value is None else f"{value:.{digits}f}"

    if d["delta"] is not None and abs(d["delta"]) <= TOLERANCE:
        return Text(fmt(d["b"]), style="dim")
    more = digits + (fmt(d["a"]) == fmt(d["b"]))
    return Text(f"{fmt(d['a'], more)} → {fmt(d['b'], more)}", style=_style(d["delta"]))
