"""`topgrasp eval`: the pipeline over every scan of a folder, scored where ground truth exists.

Ground truth is the scan's own per-point `label` field (the labelled-scene convention of
mOSD, which `topgrasp synth` follows too: 0 invalid or background, 1-9 table, 20 and above
object segments). Scans without it are run and timed, not scored. A scan that cannot be
read or processed is recorded with its error, and the run goes on.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Callable

import numpy as np

from topgrasp import __version__
from topgrasp.errors import ConfigError, InputError, TopgraspError
from topgrasp.parallel import share_cores

SCHEMA = "topgrasp.eval_report"
VERSION = 1
SCAN_EXTENSIONS = (".ply", ".pcd")
CONTACT_RADIUS = 0.005  # a contact is on an object when one of its points is this close
DASK_CONNECT_SECONDS = 10  # then a scheduler address that answers nothing is an error
SCORE_KEYS = ("precision", "recall", "f_measure", "share_f75", "boundary_precision",
              "boundary_recall", "boundary_f_measure", "table_iou", "grasp_coverage",
              "grasp_validity")


def find_scans(folder: str | Path) -> list[Path]:
    """Every PLY/PCD under `folder`, recursively, in a stable order."""
    root = Path(folder)
    if not root.is_dir():
        raise InputError(f"{folder}: not a directory of scans")
    return sorted(p for p in root.rglob("*") if p.is_file()
                  and p.suffix.lower() in SCAN_EXTENSIONS)


def category_of(path: Path, root: Path) -> str:
    """The first folder below the data set's root ('' for scans at its top)."""
    parts = path.relative_to(root).parts
    return parts[0] if len(parts) > 1 else ""


def evaluate_scan(path: Path, root: Path, config) -> dict[str, Any]:
    """One row of the report: timings, and the scores where the scan has ground truth."""
    from topgrasp.io.scene_file import raw_scene
    from topgrasp.pipeline import PIPELINE, Context, run_stages

    row: dict[str, Any] = {"path": str(path.relative_to(root)),
                           "category": category_of(path, root)}
    try:
        ctx = Context(config)
        # The load stage's cloud is the scan every result refers to (in metres): the ground
        # truth, one point per original row.
        loaded = run_stages(raw_scene(path), PIPELINE[:1], ctx)
        scene = run_stages(loaded, PIPELINE[1:], ctx)
        original = loaded.cloud.filled()
        row.update(status=scene.status, n_objects=len(scene.objects or ()),
                   n_grasps=sum(len(o.grasps) for o in scene.objects or ()),
                   seconds=sum(r.seconds for r in scene.history),
                   stages={r.name: r.seconds for r in scene.history})
        if original.labels is not None:
            row["scores"] = _scores(scene, original, config)
        return row
    except TopgraspError as e:
        error = str(e)
    except Exception as e:  # noqa: BLE001 - a bug on one scan must not cost the others
        error = (f"internal error: {type(e).__name__}: {e} (topgrasp detect {path} --debug "
                 f"shows where)")
    return {"path": row["path"], "category": row["category"], "error": " ".join(error.split())}


def _scores(scene, original, config) -> dict[str, Any]:
    from topgrasp.eval.segmentation import (boundary_scores, gt_objects, gt_physical_objects,
                                            on_original_points, segmentation_scores,
                                            table_iou)

    downsample = config["downsample"]
    voxel = downsample.voxel_size if downsample.enabled else None
    gt = gt_objects(original.labels)
    pred, table = on_original_points(original.points, scene, voxel=voxel)
    seg = segmentation_scores(gt, pred)
    gt_table = (original.labels >= 1) & (original.labels <= 9)
    scores = {k: seg[k] for k in ("precision", "recall", "f_measure", "share_f75", "n_gt",
                                  "n_pred", "over_segmented", "under_segmented")}
    scores["table_iou"] = (table_iou(gt_table, table) if scene.table is not None
                           else float(not gt_table.any()))
    if original.organized:  # boundaries are the image's: organized scans only
        scores.update(boundary_scores(_image(original, gt), _image(original, pred),
                                      seg["matched"]))
    # Grasps are scored per thing to pick up: a tin and its lid, two segments, are one object
    # (matched one-to-one to the predictions, as the segments are).
    objects = gt_physical_objects(original.labels)
    scores["n_gt_objects"] = len(np.unique(objects[objects > 0]))
    scores.update(_grasp_scores(scene, original, objects,
                                segmentation_scores(objects, pred)["matched"], config))
    return scores


def _image(cloud, values: np.ndarray) -> np.ndarray:
    """(height, width) image of per-point `values` of an organized cloud (0 where none)."""
    image = np.zeros(cloud.width * cloud.height, dtype=values.dtype)
    image[cloud.index] = values
    return image.reshape(cloud.height, cloud.width)


def _grasp_scores(scene, original, gt, matched, config) -> dict[str, Any]:
    """Coverage: the share of GT objects (`gt`: ids per original point) whose matched
    prediction got a grasp. Validity: the share of those top-ranked grasps with both contacts
    on that GT object, an opening within the gripper's, fingers and hand free of every other
    point of the scan (table, other objects), in force closure at mu = 0.5 (recomputed on the
    GT object's points' centre)."""
    from scipy.spatial import cKDTree

    from topgrasp.algorithms.collision import collisions
    from topgrasp.algorithms.grasp_metrics import force_closure

    gripper = config.gripper
    objects = {obj.id: obj for obj in scene.objects or ()}
    finite = np.isfinite(original.points).all(axis=1)
    n_gt = len(np.unique(gt[gt > 0]))
    grasped = valid = 0
    for gt_id, pred_id, f in matched:
        obj = objects.get(pred_id - 1)
        if obj is None or f <= 0 or not obj.grasps:
            continue
        grasped += 1
        g = obj.grasps[0]
        own = original.points[finite & (gt == gt_id)]
        others = original.points[finite & (gt != gt_id) & (original.labels > 0)]
        on_object = (cKDTree(own).query(g.contacts)[0] <= CONTACT_RADIUS).all()
        fits = gripper.min_opening <= g.width <= gripper.max_opening
        free = collisions(others, g.center[None], g.approach[None], g.closing[None],
                          np.array([g.width]), np.array([g.depth]), gripper,
                          clearance=0.0)[0] == 0
        closes = bool(force_closure(g.contacts, -g.normals, 0.5))
        valid += bool(on_object and fits and free and closes)
    return {"grasp_coverage": grasped / n_gt if n_gt else 1.0,
            "grasp_validity": valid / grasped if grasped else (1.0 if not n_gt else 0.0)}


EXECUTORS = ("process", "dask")


def check_executor(workers: int, executor: str, scheduler: str | None) -> None:
    """ConfigError for `run_eval` arguments that cannot run (the CLI calls it up front)."""
    if workers < 1:
        raise ConfigError(f"--workers {workers}: at least 1")
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor {executor!r}: expected one of {', '.join(EXECUTORS)}")
    if (executor == "dask") != (scheduler is not None):
        raise ConfigError("--scheduler goes with --executor dask, and --executor dask "
                          "needs --scheduler ADDRESS")


def run_eval(folder: str | Path, config, workers: int = 1,
             progress: Callable[[int, int], None] | None = None,
             executor: str = "process", scheduler: str | None = None) -> dict[str, Any]:
    """The report of `config` over every scan under `folder` (rows in path order).

    executor "process" runs `workers` local processes (1: in this one); "dask" sends each scan
    to the dask.distributed cluster at `scheduler`. Every scan is scored on its own, so the
    report is the same whichever runs it (the timings aside).
    """
    from topgrasp.eval.segmentation import dataset_scores

    check_executor(workers, executor, scheduler)
    root = Path(folder)
    scans = find_scans(root)
    if not scans:
        raise InputError(f"{folder}: no .ply or .pcd scan below it")
    progress = progress or (lambda done, total: None)
    if executor == "dask":
        rows = _on_dask(scans, root, config, scheduler, progress)
    elif workers <= 1:
        rows = []
        for path in scans:
            rows.append(evaluate_scan(path, root, config))
            progress(len(rows), len(scans))
    else:
        # spawn, not fork: a forked child inherits the locks of the parent's threads (the
        # quality stage's pool) in whatever state they were, and can hang on them
        with ProcessPoolExecutor(max_workers=workers,
                                 mp_context=multiprocessing.get_context("spawn"),
                                 initializer=share_cores, initargs=(workers,)) as pool:
            futures = [pool.submit(evaluate_scan, p, root, config) for p in scans]
            for k, _ in enumerate(as_completed(futures)):
                progress(k + 1, len(scans))
            rows = [f.result() for f in futures]
    scored = [{**r["scores"], "category": r["category"]} for r in rows if "scores" in r]
    # a score a scan lacks (boundaries of an unorganized scan) is averaged over those with it
    summary = dataset_scores([{k: r.get(k) for k in SCORE_KEYS + ("category",)}
                              for r in scored]) \
        if scored else {}
    return {"schema": SCHEMA, "version": VERSION, "generator": f"topgrasp {__version__}",
            "dataset": str(root), "config": config.as_dict(), "n_scans": len(rows),
            "n_scored": len(scored), "failures": [r for r in rows if "error" in r],
            "summary": summary, "scans": rows}


def _on_dask(scans, root, config, scheduler, progress) -> list[dict]:
    """Rows computed on a running dask.distributed cluster (its workers need topgrasp and
    must see the scans at the same paths, e.g. on a shared file system)."""
    try:
        from distributed import Client, as_completed as completed
    except ImportError:
        raise ConfigError("--executor dask needs dask.distributed: "
                          "pip install 'topgrasp[dask]'") from None
    try:
        client = Client(scheduler, timeout=DASK_CONNECT_SECONDS)
    except (OSError, TimeoutError) as e:
        raise InputError(f"--scheduler {scheduler}: no dask scheduler there ({e})") from None
    with client:
        # pure=False: two scans with the same path and config still run (never deduplicated)
        futures = client.map(evaluate_scan, scans, root=root, config=config, pure=False)
        for k, _ in enumerate(completed(futures)):
            progress(k + 1, len(scans))
        return client.gather(futures)


def parse_bars(bars: list[str]) -> list[tuple[str, float]]:
    """`--fail-under METRIC=VALUE` bars, validated before anything runs."""
    parsed = []
    for bar in bars:
        name, sep, value = bar.partition("=")
        if not sep or name not in SCORE_KEYS:
            raise ConfigError(f"--fail-under {bar!r}: expected METRIC=VALUE with METRIC one "
                              f"of {', '.join(SCORE_KEYS)}")
        try:
            parsed.append((name, float(value)))
        except ValueError:
            raise ConfigError(f"--fail-under {bar!r}: {value!r} is not a number") from None
    return parsed


def check_bars(report: dict[str, Any], bars: list[tuple[str, float]]) -> list[str]:
    """The bars the report's overall scores miss (a score it lacks misses)."""
    overall = overall_scores(report)
    missed = []
    for name, limit in bars:
        got = overall.get(name)
        if got is None or got < limit:
            missed.append(f"{name} {got if got is None else round(got, 4)} < {limit}")
    return missed


def overall_scores(report: dict[str, Any]) -> dict[str, float | None]:
    """The data set's mean of each score (None when no scan was scored)."""
    return {k: report["summary"].get(k) for k in SCORE_KEYS}


def stage_seconds(report: dict[str, Any]) -> dict[str, list[float]]:
    """Seconds per stage over the scans that ran it, stages in pipeline order (a scan that
    stopped early, e.g. without a table, has no time for the later stages)."""
    times: dict[str, list[float]] = {}
    for row in report["scans"]:
        for stage, seconds in row.get("stages", {}).items():
            times.setdefault(stage, []).append(seconds)
    return times


def markdown(report: dict[str, Any], figures: list[str] = ()) -> str:
    """Summary, per category, the `figures` (PNG names next to report.md), time per stage,
    then the scans, worst F-measure first, and the failures."""
    overall = overall_scores(report)
    lines = [f"# topgrasp eval: {report['dataset']}", "",
             f"{report['n_scans']} scans, {report['n_scored']} with ground truth, "
             f"{len(report['failures'])} failed.", "",
             "| " + " | ".join(SCORE_KEYS) + " |", "|" + "---|" * len(SCORE_KEYS),
             "| " + " | ".join(_fmt(overall.get(k)) for k in SCORE_KEYS) + " |", ""]
    categories = report["summary"].get("per_category", {})
    if categories:
        lines += ["## Per category", "", "| category | scans | " + " | ".join(SCORE_KEYS) + " |",
                  "|---|---|" + "---|" * len(SCORE_KEYS)]
        lines += [f"| {name} | {v['n_scenes']} | "
                  + " | ".join(_fmt(v.get(k)) for k in SCORE_KEYS) + " |"
                  for name, v in sorted(categories.items())]
        lines.append("")
    if figures:
        lines += ["## Figures", ""]
        for name in figures:  # a paragraph each: side by side they would not fit
            lines += [f"![{Path(name).stem}]({name})", ""]
    times = stage_seconds(report)
    if times:
        lines += ["## Time per stage", "", "| stage | scans | mean ms | median ms |",
                  "|---|---|---|---|"]
        lines += [f"| {stage} | {len(t)} | {np.mean(t) * 1000:.1f} | {np.median(t) * 1000:.1f} |"
                  for stage, t in times.items()]
        total = [r["seconds"] for r in report["scans"] if "seconds" in r]
        lines += [f"| total | {len(total)} | {np.mean(total) * 1000:.1f} | "
                  f"{np.median(total) * 1000:.1f} |", ""]
    scored = sorted((r for r in report["scans"] if "scores" in r),
                    key=lambda r: r["scores"]["f_measure"])
    lines += ["## Scans, worst first", "", "| scan | F | %75 | objects gt/found | grasps | "
              "over/under | ms |", "|---|---|---|---|---|---|---|"]
    for r in scored:
        s = r["scores"]
        lines.append(f"| {r['path']} | {s['f_measure']:.3f} | {s['share_f75']:.2f} | "
                     f"{s['n_gt']}/{s['n_pred']} | {r['n_grasps']} | {s['over_segmented']}/"
                     f"{s['under_segmented']} | {r['seconds'] * 1000:.0f} |")
    if report["failures"]:
        lines += ["", "## Failures", ""] + [f"- {r['path']}: {r['error']}"
                                             for r in report["failures"]]
    return "\n".join(lines) + "\n"


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.3f}"
