"""The physics study: how the geometric checks and the score compare with the simulator.

On scenes with ground truth (topgrasp synth's), every kept grasp and, per object, the best
few candidates each geometric check rejected (algorithms/grasps.py's CHECKS) are tried in
the simulator. From their outcomes: the success of top-1 and of all kept grasps per object
kind, how often each check's rejects would have held, how well the score ranks the kept
grasps (ROC AUC), and which check lets through the failures it is there to stop.

`scripts/sim_study.py FOLDER` (make sim-study) prints the tables; the README has them.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

from topgrasp.io.results import sidecar_of
from topgrasp.sim.results import attempts_of, roc_auc, tried
from topgrasp.sim.scene import Truth

#: The check whose job it was to stop a kept grasp that failed for each reason: a hand that
#: hits something is the collision check's, a grasp that slips or is pushed away the force
#: closure's (with its friction), fingers that close on nothing the outline's (candidates).
ACCOUNTABLE = {
    "collided": "collision",
    "slipped": "closure",
    "pushed": "closure",
    "missed": "outline",
}


def study_scene(path: Path, config, per_check: int = 2) -> list[dict[str, Any]]:
    """The simulated rows of one scan: its kept grasps (group "kept") and its objects'
    rejected candidates (group: the check that rejected them)."""
    from topgrasp.algorithms import grasps
    from topgrasp.io.jsonfile import read_json
    from topgrasp.io.scene_file import raw_scene
    from topgrasp.pipeline import Context, run_stages, stages_after
    from topgrasp.stages.grasp import antipodal_options

    sidecar_path = sidecar_of(path)
    truth = Truth(read_json(sidecar_path), str(sidecar_path))
    ctx = Context(config)
    scene = run_stages(raw_scene(path), ["load", *stages_after("load")], ctx)
    objects = [o for o in scene.objects or () if o.top is not None and o.top.outline is not None]
    cloud, clearance = scene.cloud, config["grasp"].clearance
    groups = {"kept": [(o.id, o.grasps) for o in objects]}
    if objects and cloud is not None:
        reachable = grasps.reachable_points(cloud.points, scene.table, scene.objects, clearance)
        middle = grasps.table_middle(cloud.points, scene.table)
        options = antipodal_options(config["grasp"])
        for obj in objects:
            found = grasps.rejected_candidates(
                cloud.points,
                scene.table,
                obj,
                reachable,
                middle,
                config.gripper,
                per_check=per_check,
                kept=obj.grasps,
                **options,
            )
            for check, candidates in found.items():
                groups.setdefault(check, []).append((obj.id, candidates))
    labels, attempts, tried_grasps = [], [], []
    for group, pairs in groups.items():
        for attempt in attempts_of(pairs, clearance):
            labels.append(group)
            attempts.append(attempt)
        tried_grasps += [g for _, found in pairs for g in found]
    rows = tried(truth, attempts, config.gripper, config.sim)
    return [
        {
            "scan": path.name,
            "category": path.parent.name,
            "group": group,
            "method": g.method,
            "width": g.width,
            "opening": g.opening,
            "depth": g.depth,
            "metrics": dict(g.metrics),
            **row,
        }
        for group, g, row in zip(labels, tried_grasps, rows)
    ]


def _share(rows) -> dict[str, Any]:
    held = sum(r["held"] for r in rows)
    return {"n": len(rows), "held": held, "share": held / len(rows) if rows else None}


def tables(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The study's numbers from its rows."""
    kept = [r for r in rows if r["group"] == "kept"]
    kinds = sorted({r["kind"] for r in kept})
    per_kind = {
        kind: {
            "top1": _share([r for r in kept if r["kind"] == kind and r["rank"] == 0]),
            "all": _share([r for r in kept if r["kind"] == kind]),
            "auc": roc_auc(
                [r["score"] for r in kept if r["kind"] == kind],
                [r["held"] for r in kept if r["kind"] == kind],
            ),
        }
        for kind in kinds
    }
    failures: dict[str, int] = defaultdict(int)
    for r in kept:
        if not r["held"]:
            failures[ACCOUNTABLE[r["reason"]]] += 1
    checks = sorted({r["group"] for r in rows} - {"kept"})
    return {
        "n_scans": len({r["scan"] for r in rows}),
        "top1": _share([r for r in kept if r["rank"] == 0]),
        "all": _share(kept),
        "auc": roc_auc([r["score"] for r in kept], [r["held"] for r in kept]),
        "kinds": per_kind,
        "rejected": {c: _share([r for r in rows if r["group"] == c]) for c in checks},
        "let_through": dict(failures),
        "reasons": {reason: sum(r["reason"] == reason for r in kept) for reason in ACCOUNTABLE},
    }


def markdown(numbers: dict[str, Any]) -> str:
    def cell(part):
        return "-" if part["share"] is None else f"{part['held']}/{part['n']} ({part['share']:.2f})"

    def auc(value):
        return "-" if value is None else f"{value:.2f}"

    lines = [
        f"{numbers['n_scans']} scenes; top-1 held {cell(numbers['top1'])}, all kept "
        f"{cell(numbers['all'])}, ROC AUC of the score {auc(numbers['auc'])}.",
        "",
        "| kind | top-1 held | all kept held | AUC |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {k} | {cell(v['top1'])} | {cell(v['all'])} | {auc(v['auc'])} |"
        for k, v in numbers["kinds"].items()
    ]
    lines += ["", "| rejected by | tried | would have held |", "|---|---|---|"]
    lines += [f"| {c} | {v['n']} | {cell(v)} |" for c, v in numbers["rejected"].items()]
    lines += [
        "",
        "Kept grasps that failed, by the check that should have stopped them: "
        + ", ".join(f"{k} {v}" for k, v in sorted(numbers["let_through"].items()))
        + "; by reason: "
        + ", ".join(f"{k} {v}" for k, v in numbers["reasons"].items()),
    ]
    return "\n".join(lines) + "\n"


def _one(args):
    path, config, per_check = args
    return study_scene(path, config, per_check)


def run(folder: Path, config, workers: int = 2, per_check: int = 2) -> list[dict[str, Any]]:
    """The rows of every scan with a sidecar under `folder`, `workers` processes at once."""
    from topgrasp.parallel import scan_processes

    scans = sorted(
        p
        for p in Path(folder).rglob("*")
        if p.suffix in (".ply", ".pcd") and sidecar_of(p).is_file()
    )
    with scan_processes(workers) as pool:
        done = pool.map(_one, [(p, config, per_check) for p in scans])
        return [row for rows in done for row in rows]
