"""`topgrasp sim`'s document: every grasp of a grasps JSON tried in the simulator, with the
success rates per object kind.

The grasps are tried with the gripper they were planned for (the document's own
`config.gripper`), opened by the grasp stage's clearance on each side, as the collision
check saw them.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from topgrasp import __version__
from topgrasp.errors import InputError
from topgrasp.gripper import Gripper
from topgrasp.io.results import grasp_from, sidecar_of
from topgrasp.sim.scene import Attempt, Truth, simulate
from topgrasp.sim.trial import REASONS
from topgrasp.simulation import Simulation

SCHEMA = "topgrasp.sim"
VERSION = 1


def sidecar_path(doc: dict[str, Any], doc_path: str | Path) -> Path:
    """The ground truth of a grasps document's scan: `<stem>.gt.json` beside the scan (its
    input.path as written), or in the document's folder.

    Raises InputError when neither is there, naming the flag of `truth`.
    """
    beside = sidecar_of(doc["input"]["path"])
    for candidate in (beside, Path(doc_path).parent / beside.name):
        if candidate.is_file():
            return candidate
    raise InputError(
        naming=lambda n: (
            f"{doc_path}: no ground truth {beside} beside its scan, nor in "
            f"{Path(doc_path).parent}; give it with {n('truth')}"
        )
    )


def attempts_of(objects, clearance: float) -> list[tuple[int, int, float, Attempt]]:
    """(object id, rank, score, Attempt) of every grasp of `objects`: (id, Grasps best
    first) pairs; the fingers open to the grasp's opening and the grasp stage's `clearance`
    on each side, as the collision check saw them."""
    return [
        (
            int(obj_id),
            rank,
            float(g.score),
            Attempt(np.asarray(g.pose, float), max(g.width, g.opening) + 2.0 * clearance, g.depth),
        )
        for obj_id, grasps in objects
        for rank, g in enumerate(grasps)
    ]


def tried(truth: Truth, attempts, gripper, settings: Simulation) -> list[dict[str, Any]]:
    """One row per attempt of `attempts_of`: which object of the truth it took, and what the
    simulator did with it."""
    outcomes = simulate(truth, [a for *_, a in attempts], gripper, settings)
    return [
        {
            "object": obj_id,
            "rank": rank,
            "score": score,
            "truth": truth.names[target],
            "kind": truth.kinds[target],
            **outcome.as_dict(),
            "hit": [truth.body_name(name, target) for name in outcome.hit],
        }
        for (obj_id, rank, score, _), (target, outcome) in zip(attempts, outcomes)
    ]


def simulate_document(
    doc: dict[str, Any], sidecar: dict[str, Any], settings: Simulation, where: str
) -> dict[str, Any]:
    """The sim document of grasps document `doc` tried on the ground truth `sidecar`
    (`where` names it in errors)."""
    clearance = float(doc["config"].get("grasp", {}).get("clearance", 0.0))
    objects = [(o["id"], [grasp_from(g) for g in o["grasps"]]) for o in doc["objects"]]
    attempts = attempts_of(objects, clearance)
    rows = tried(Truth(sidecar, where), attempts, Gripper(**doc["config"]["gripper"]), settings)
    return {
        "schema": SCHEMA,
        "version": VERSION,
        "generator": f"topgrasp {__version__}",
        "input": doc["input"]["path"],
        "ground_truth": where,
        "gripper": doc["config"]["gripper"],
        "sim": {k: getattr(settings, k) for k in settings.__dataclass_fields__},
        "summary": summary(rows),
        "grasps": rows,
    }


def roc_auc(scores, positive) -> float | None:
    """The probability that a random positive scores above a random negative (ties half):
    the area under the ROC curve, by the rank-sum (Mann-Whitney) formula. None without
    both classes."""
    from scipy.stats import rankdata

    scores, positive = np.asarray(scores, float), np.asarray(positive, bool)
    n_pos, n_neg = int(positive.sum()), int((~positive).sum())
    if n_pos == 0 or n_neg == 0:
        return None
    ranks = rankdata(scores)
    return float((ranks[positive].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def _rate(rows: list[dict[str, Any]]) -> dict[str, Any]:
    held = sum(bool(r["held"]) for r in rows)
    return {"n": len(rows), "held": held, "success": held / len(rows) if rows else None}


def summary(rows: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Success of the top-1 grasps (rank 0) and of all, overall and per object kind, how
    many failed for each reason, and how well the score ranks them (ROC AUC of the score
    against held)."""
    rows = list(rows)
    kinds = defaultdict(list)
    for r in rows:
        kinds[r["kind"]].append(r)
    return {
        "top1": _rate([r for r in rows if r["rank"] == 0]),
        "all": _rate(rows),
        "reasons": {k: sum(r["reason"] == k for r in rows) for k in REASONS},
        "auc": roc_auc([r["score"] for r in rows], [r["held"] for r in rows]),
        "kinds": {
            kind: {"top1": _rate([r for r in group if r["rank"] == 0]), "all": _rate(group)}
            for kind, group in sorted(kinds.items())
        },
    }
