"""The PNG figures of an eval report: score distributions, scores per category, time per stage.

Built with matplotlib's object API (`Figure`, never pyplot): no global state and no GUI
backend, so it runs headless and in any process; `savefig` renders PNGs with Agg whatever
backend the user configured. matplotlib is imported only here, when figures are drawn.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from topgrasp.eval.runner import overall_scores, stage_seconds
from topgrasp.io.atomic import atomic_output, remove_output

#: the scores drawn, with their axis labels (precision and recall are folded into F)
METRICS = (
    ("f_measure", "F-measure"),
    ("share_f75", "share F > 0.75"),
    ("boundary_f_measure", "boundary F"),
    ("table_iou", "table IoU"),
    ("grasp_coverage", "grasp coverage"),
    ("grasp_validity", "grasp validity"),
)
DPI = 120
FIGURES = ("scores.png", "categories.png", "stages.png", "stability.png", "sim.png")
SIZE = (10, 5.2)  # inches: 1200 x 624 pixels at DPI


def write_figures(report: dict[str, Any], outdir: str | Path) -> list[Path]:
    """Write scores.png and categories.png (when some scan was scored), stages.png (when
    some scan was processed), stability.png (when the noise-stability check followed
    some top grasp) and sim.png (when some grasp was simulated) into `outdir`; returns the
    paths written, in that order. A figure of an earlier run that this one does not draw is
    removed: it would belie the report beside it."""
    scored = [r for r in report["scans"] if "scores" in r]
    drawers = [("scores.png", _scores), ("categories.png", _categories)] if scored else []
    if stage_seconds(report):
        drawers.append(("stages.png", _stages))
    if (report.get("stability") or {}).get("n_pairs"):
        drawers.append(("stability.png", _stability))
    if (report.get("sim") or {}).get("summary", {}).get("all", {}).get("n"):
        drawers.append(("sim.png", _sim))
    for name in sorted(set(FIGURES) - {name for name, _ in drawers}):
        remove_output(Path(outdir) / name)
    written = []
    for name, draw in drawers:
        path = Path(outdir) / name
        figure = draw(report)
        with atomic_output(path) as tmp:
            figure.savefig(tmp, format="png", dpi=DPI)
        written.append(path)
    return written


def _figure(title: str, **subplots):
    from matplotlib.figure import Figure

    figure = Figure(figsize=SIZE, layout="constrained")
    figure.suptitle(title, fontsize=13)
    return figure, figure.subplots(**subplots)


def _label(category: str) -> str:
    return category or "(top folder)"


def _colours(n: int):
    from matplotlib import colormaps

    return [colormaps["tab10"](k % 10) for k in range(n)]


def _scores(report):
    """Per metric every scan as a dot (coloured by its category) over a box spanning the
    middle half of the values, with the median as a line and the mean as a diamond: the
    scores pile up at 0, 0.5 and 1, which a histogram or a box alone would hide."""
    scored = [r for r in report["scans"] if "scores" in r]
    categories = sorted({r["category"] for r in scored})
    figure, ax = _figure(
        f"Per-scan scores: {len(scored)} scored scans of "
        f"{Path(report['dataset']).name or report['dataset']}"
    )
    metrics = _drawn(report)
    rows = np.arange(len(metrics))[::-1]  # the first metric on top
    # NaN where a scan lacks the score (boundaries of an unorganized scan): not drawn
    values = [np.array([r["scores"].get(key, np.nan) for r in scored]) for key, _ in metrics]
    # drawn by hand, not with Axes.boxplot, whose orientation argument changed in 3.10
    q1, median, q3 = np.nanpercentile(values, [25, 50, 75], axis=1)
    box = ax.barh(
        rows, q3 - q1, left=q1, height=0.6, color="0.92", edgecolor="0.5", label="middle half"
    )
    line = ax.vlines(median, rows - 0.3, rows + 0.3, color="0.3", linewidth=2, label="median")
    jitter = np.random.default_rng(0).uniform(-0.22, 0.22, len(scored))  # fixed: same picture
    dots = []
    for category, colour in zip(categories, _colours(len(categories))):
        mine = np.array([r["category"] == category for r in scored])
        dots.append(
            ax.scatter(
                np.concatenate([v[mine] for v in values]),
                np.concatenate([row + jitter[mine] for row in rows]),
                s=22,
                color=colour,
                alpha=0.75,
                edgecolors="white",
                linewidths=0.4,
                zorder=3,
                label=f"{_label(category)} ({mine.sum()})",
            )
        )
    means = [np.nanmean(v) for v in values]
    diamond = ax.scatter(means, rows, marker="D", s=55, color="black", zorder=4, label="mean")
    ax.set_yticks(
        rows, [f"{label}\nmean {mean:.3f}" for (_, label), mean in zip(metrics, means)], fontsize=11
    )
    ax.set_xlim(-0.03, 1.03)
    ax.set_ylim(-0.6, len(metrics) - 0.35)
    ax.set_xlabel("per-scan score (0 to 1, higher is better)")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(
        handles=[*dots, diamond, line, box],
        title="scans (per category)",
        loc="center left",
        bbox_to_anchor=(1.01, 0.5),
        frameon=False,
    )
    return figure


def _drawn(report) -> list[tuple[str, str]]:
    """The METRICS the report has an overall mean of (boundaries need organized scans)."""
    overall = overall_scores(report)
    return [(key, label) for key, label in METRICS if overall.get(key) is not None]


def _categories(report):
    """Grouped bars: per category (and all scans) the mean of each metric, scan counts in the
    group's label."""
    summary = report["summary"]
    groups = [(f"all\n{summary['n_scenes']} scans", overall_scores(report))]
    per_category = summary["per_category"]
    if len(per_category) > 1:  # one category would only repeat "all"
        groups += [
            (f"{_label(name)}\n{means['n_scenes']} scans", means)
            for name, means in per_category.items()
        ]
    figure, ax = _figure("Mean scores per category")
    metrics = _drawn(report)
    width = 0.8 / len(metrics)
    x = np.arange(len(groups))
    for k, ((key, label), colour) in enumerate(zip(metrics, _colours(len(metrics)))):
        heights = [means.get(key, np.nan) for _, means in groups]
        bars = ax.bar(
            x + (k - (len(metrics) - 1) / 2) * width,
            heights,
            width * 0.92,
            color=colour,
            label=label,
        )
        ax.bar_label(bars, fmt="%.2f", fontsize=7, padding=2, rotation=90)
    ax.set_xticks(x, [name for name, _ in groups], fontsize=10)
    ax.set_ylim(0, 1.12)  # room for the value labels above bars at 1
    ax.set_yticks(np.linspace(0, 1, 6))
    ax.set_ylabel("mean over the category's scans (higher is better)")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    return figure


def _stages(report):
    """Left, mean milliseconds per stage (pipeline order, top down) with the median as a tick;
    right, the distribution of the scans' total time."""
    times = stage_seconds(report)
    totals = np.array([r["seconds"] for r in report["scans"] if "seconds" in r]) * 1000
    figure, (left, right) = _figure(
        f"Time per scan, {len(totals)} scans", ncols=2, width_ratios=(3, 2)
    )
    rows = np.arange(len(times))[::-1]
    means = [np.mean(t) * 1000 for t in times.values()]
    medians = [np.median(t) * 1000 for t in times.values()]
    left.barh(rows, means, color="tab:blue", alpha=0.8, label="mean")
    left.scatter(medians, rows, marker="|", s=250, color="black", zorder=3, label="median")
    longest = max(max(means), max(medians))
    for row, mean, med in zip(rows, means, medians):  # the mean, past its bar and tick
        left.text(
            max(mean, med) + longest * 0.02,
            row,
            f"{mean:.1f}" if mean >= 0.1 else "< 0.1",
            va="center",
            fontsize=9,
        )
    left.set_yticks(rows, list(times), fontsize=10)
    left.set_xlim(0, longest * 1.18)  # room for the value labels
    left.set_xlabel("milliseconds per scan")
    left.set_title("per stage", fontsize=11)
    left.grid(axis="x", alpha=0.3)
    left.legend(loc="lower right", frameon=False)
    right.hist(totals, bins=min(20, max(5, len(totals) // 2)), color="tab:gray", edgecolor="white")
    median = np.median(totals)
    right.axvline(median, color="black", linestyle="--", label=f"median {median:.0f} ms")
    right.set_xlabel("milliseconds per scan, all stages")
    right.set_ylabel("scans")
    right.set_title("total", fontsize=11)
    right.yaxis.get_major_locator().set_params(integer=True)
    right.legend(frameon=False)
    return figure


def _stability(report):
    """The noise-stability check: per pair (a top grasp, noise-free against one noisy copy)
    how far the centre moved (left) and the closing axis turned (right), as histograms with
    the stable limits; lost grasps are counted in the titles."""
    from topgrasp.eval.stability import STABLE_DEG, STABLE_MM

    stability = report["stability"]
    objects = [o for r in report["scans"] for o in r.get("stability", {}).get("objects", ())]
    moved = np.array([m for o in objects for m in o["moved_mm"] if m is not None])
    turned = np.array([t for o in objects for t in o["turned_deg"] if t is not None])
    share = stability["share"]
    figure, (left, right) = _figure(
        f"Top grasps under {stability['sigma'] * 1000:g} mm of depth noise, "
        f"{stability['seeds']} seeds: {stability['n_stable']} of {stability['n_pairs']} "
        f"stable ({share:.1%}), {stability['n_lost']} lost",
        ncols=2,
    )
    for ax, values, limit, unit, top in (
        (left, moved, STABLE_MM, "mm", None),
        (right, turned, STABLE_DEG, "degrees", 90.0),
    ):
        # a long tail (a grasp that jumped across the object) on a scale that keeps the
        # stable ones readable
        cap = (
            top
            if top is not None
            else max(4 * limit, float(np.percentile(values, 95)) if len(values) else limit)
        )
        shown = np.minimum(values, cap)
        ax.hist(shown, bins=np.linspace(0, cap, 41), color="tab:blue", edgecolor="white")
        ax.axvline(limit, color="black", linestyle="--", label=f"stable up to {limit:g} {unit}")
        beyond = int(np.count_nonzero(values > limit))
        ax.set_title(
            f"{'centre moved' if unit == 'mm' else 'closing axis turned'}: "
            f"{beyond} of {len(values)} beyond",
            fontsize=11,
        )
        ax.set_xlabel(
            f"{unit} (noise-free against each noisy copy"
            f"{'; the last bin holds the rest' if top is None else ''})"
        )
        ax.set_ylabel("top grasps")
        ax.yaxis.get_major_locator().set_params(integer=True)
        ax.legend(frameon=False)
    return figure


def _sim(report):
    """The physics check: per object kind, the share of top-1 grasps and of all grasps held
    (left), and how many failed for each reason (right)."""
    summary = report["sim"]["summary"]
    kinds = list(summary["kinds"])
    figure, (left, right) = _figure(
        f"Grasps tried in the simulator: top-1 {summary['top1']['held']} of "
        f"{summary['top1']['n']} held, all {summary['all']['held']} of {summary['all']['n']}",
        ncols=2,
    )
    x = np.arange(len(kinds))
    for offset, key, label in ((-0.2, "top1", "top-1"), (0.2, "all", "all grasps")):
        shares = [summary["kinds"][k][key]["success"] for k in kinds]
        left.bar(x + offset, [np.nan if v is None else v for v in shares], 0.4, label=label)
    left.set_xticks(x, kinds, rotation=30, ha="right")
    left.set_ylim(0, 1)
    left.set_ylabel("share held")
    left.legend(frameon=False)
    reasons = summary["reasons"]
    right.bar(list(reasons), list(reasons.values()), color="tab:red")
    right.set_ylabel("failed grasps")
    right.set_title("why they failed", fontsize=11)
    right.yaxis.get_major_locator().set_params(integer=True)
    return figure
