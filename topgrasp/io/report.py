"""The quality report: a readable summary per object and grasp, as Markdown."""

from __future__ import annotations

from typing import Any


def summary_rows(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per object (and per grasp), shared by the Markdown file and the terminal table."""
    rows = []
    for obj in doc["objects"]:
        top = obj["top_surface"]
        base = {
            "object": obj["id"],
            "points": obj["n_points"],
            "height": None if top is None else top["height"],
            "status": obj["status"],
        }
        if not obj["grasps"]:
            rows.append({**base, "grasp": None})
        for k, g in enumerate(obj["grasps"]):
            rows.append(
                {
                    **base,
                    "grasp": k,
                    "method": g["method"],
                    "width": g["width"],
                    "score": g["score"],
                    "center": g["center"],
                    "metrics": g["metrics"],
                    "learned_deg": (g.get("learned") or {}).get("angle_to_geometric_deg"),
                }
            )
    return rows


def has_learned(doc: dict[str, Any]) -> bool:
    """Whether an orientation model ran: then the tables show the learned closing's angle
    to the geometric one (`learned_deg`), the one number that says whether they agree."""
    return any(g.get("learned") for obj in doc["objects"] for g in obj["grasps"])


SEED_METRICS = ("seed_msv", "seed_vew", "seed_gii")
HEADLINE_METRICS = ("force_closure", "friction_score", "epsilon")


def headline_metrics(doc: dict[str, Any]) -> list[str]:
    """The few metrics a terminal table has room for: the report's own for its seed grasps."""
    seed = any(g["method"] == "seed" for obj in doc["objects"] for g in obj["grasps"])
    return [m for m in (SEED_METRICS if seed else HEADLINE_METRICS) if m in metric_names(doc)]


def metric_names(doc: dict[str, Any]) -> list[str]:
    names: list[str] = []
    for obj in doc["objects"]:
        for g in obj["grasps"]:
            names += [m for m in g["metrics"] if m not in names]
    return names


def fmt(value: Any, digits: int = 4) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    if isinstance(value, list):
        return "(" + ", ".join(f"{v:.3f}" for v in value) + ")"
    return str(value)


def markdown(doc: dict[str, Any]) -> str:
    metrics = metric_names(doc)
    lines = [
        f"# topgrasp quality report: {doc['input']['path']}",
        "",
        f"- status: {doc['status']}",
        f"- points: {doc['input']['n_points']} in the file, {doc['n_points']} after filtering",
        f"- objects: {len(doc['objects'])}, grasps: "
        f"{sum(len(o['grasps']) for o in doc['objects'])}",
        f"- time: {doc['total_seconds'] * 1000:.0f} ms "
        + "("
        + ", ".join(f"{t['stage']} {t['seconds'] * 1000:.0f}" for t in doc["timings"])
        + ")",
        "",
        "Frame: input (the file's), metres. Widths and centres of the grasps:",
        "",
    ]
    learned = has_learned(doc)
    head = (
        ["object", "points", "top height", "grasp", "method", "width", "score", "center"]
        + metrics
        + (["learned closing (deg)"] if learned else [])
        + ["status"]
    )
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in summary_rows(doc):
        cells = [
            r["object"],
            r["points"],
            fmt(r["height"]),
            fmt(r["grasp"]),
            fmt(r.get("method")),
            fmt(r.get("width")),
            fmt(r.get("score"), 3),
            fmt(r.get("center")),
        ]
        cells += [fmt(r.get("metrics", {}).get(m), 6) for m in metrics]
        cells += ([fmt(r.get("learned_deg"), 1)] if learned else []) + [r["status"]]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    if doc.get("config", {}).get("grasp", {}).get("method") == "antipodal":
        lines += ["", RANKING]
    return "\n".join(lines) + "\n"


#: how an object's grasps are ranked, below the table (algorithms/selection.py has it all)
RANKING = (
    "Each object's grasps are ranked by score: quality (0.5 closure, from the "
    "closure_margin_deg shown, full from 85 % of atan(mu) on elongated tops down to "
    "60 % on round and square ones; 0.4 centring; 0.1 narrowness) weighed 0.95 to "
    "0.8, and a preference weighed 0.05 to 0.2 for closing towards the middle of the "
    "table, so that among about equally good grasps the same one wins under sensor "
    "noise. epsilon and the grasp-matrix metrics are shown, not scored: a grasp with "
    "a larger margin or epsilon can rank lower."
)
