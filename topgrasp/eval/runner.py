"""`topgrasp eval`: the pipeline over every scan of a folder, scored where ground truth exists.

Ground truth is the scan's own per-point `label` field (the labelled-scene convention of
mOSD, which `topgrasp synth` follows too: 0 invalid or background, 1-9 table, 20 and above
object segments). Scans without it are run and timed, not scored. A scan that cannot be
read or processed is recorded with its error, and the run goes on.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import as_completed
from pathlib import Path
from typing import Any

import numpy as np

from topgrasp import __version__
from topgrasp.errors import ConfigError, InputError, TopgraspError
from topgrasp.parallel import scan_processes

SCHEMA = "topgrasp.eval_report"
VERSION = 1
SCAN_EXTENSIONS = (".ply", ".pcd")
CONTACT_RADIUS = 0.005  # a contact is on an object when one of its points is this close
DASK_CONNECT_SECONDS = 10  # then a scheduler address that answers nothing is an error
NOISE_SIGMA = 0.001  # eval --noise-sigma's default: 1 mm of depth noise
SCORE_KEYS = (
    "precision",
    "recall",
    "f_measure",
    "share_f75",
    "boundary_precision",
    "boundary_recall",
    "boundary_f_measure",
    "table_iou",
    "grasp_coverage",
    "grasp_validity",
)


def find_scans(folder: str | Path) -> list[Path]:
    """Every PLY/PCD under `folder`, recursively, in a stable order."""
    root = Path(folder)
    if not root.is_dir():
        raise InputError(f"{folder}: not a directory of scans")
    return sorted(p for p in root.rglob("*") if p.is_file() and p.suffix.lower() in SCAN_EXTENSIONS)


def category_of(path: Path, root: Path) -> str:
    """The first folder below the data set's root ('' for scans at its top)."""
    parts = path.relative_to(root).parts
    return parts[0] if len(parts) > 1 else ""


def evaluate_scan(
    path: Path,
    root: Path,
    config,
    noise_seeds: int = 0,
    noise_sigma: float = NOISE_SIGMA,
    simulate: bool = False,
) -> dict[str, Any]:
    """One row of the report: timings, the scores where the scan has ground truth, with
    `noise_seeds` > 0 how far each object's top grasp moves under `noise_sigma` metres of
    depth noise (eval/stability.py), and with `simulate` every grasp tried in the physics
    simulator on the scan's ground-truth sidecar, where it has one (sim/)."""
    from topgrasp.io.scene_file import raw_scene
    from topgrasp.pipeline import Context, run_stages, stages_after

    row: dict[str, Any] = {"path": str(path.relative_to(root)), "category": category_of(path, root)}
    try:
        ctx = Context(config)
        # The load stage's cloud is the scan every result refers to (in metres): the ground
        # truth, one point per original row.
        loaded = run_stages(raw_scene(path), ["load"], ctx)
        scene = run_stages(loaded, stages_after("load"), ctx)
        original = loaded.cloud.filled()
        row.update(
            status=scene.status,
            n_objects=len(scene.objects or ()),
            n_grasps=sum(len(o.grasps) for o in scene.objects or ()),
            seconds=sum(r.seconds for r in scene.history),
            stages={r.name: r.seconds for r in scene.history},
        )
        # read once, and only where it is used: an unreadable one fails those scans alone
        sidecar = _ground_truth(path) if original.labels is not None or simulate else None
        if original.labels is not None:
            row["scores"] = _scores(scene, original, config, sidecar)
        if simulate and sidecar is not None and sidecar.get("objects"):
            row["sim"] = _simulated(scene, sidecar, config, path)
        if noise_seeds > 0:
            from topgrasp.eval.stability import noise_stability

            row["stability"] = noise_stability(
                loaded,
                scene,
                lambda noisy: run_stages(noisy, stages_after("load"), Context(config)),
                noise_sigma,
                noise_seeds,
                scene.voxel_size,
            )
        return row
    except TopgraspError as e:
        error = str(e)
    except Exception as e:  # noqa: BLE001 - a bug on one scan must not cost the others
        error = (
            f"internal error: {type(e).__name__}: {e} (topgrasp detect {path} --debug shows where)"
        )
    return {"path": row["path"], "category": row["category"], "error": " ".join(error.split())}


def _scores(scene, original, config, sidecar: dict | None) -> dict[str, Any]:
    """The scan's scores against its labels (and its ground-truth `sidecar`, if any)."""
    from topgrasp.eval.segmentation import (
        boundary_scores,
        gt_objects,
        gt_physical_objects,
        segmentation_scores,
        table_iou,
    )
    from topgrasp.io.original_points import on_original_points

    gt = gt_objects(original.labels)
    pred, table = on_original_points(original.points, scene, voxel=scene.voxel_size)
    seg = segmentation_scores(gt, pred)
    gt_table = (original.labels >= 1) & (original.labels <= 9)
    scores = {
        k: seg[k]
        for k in (
            "precision",
            "recall",
            "f_measure",
            "share_f75",
            "n_gt",
            "n_pred",
            "over_segmented",
            "under_segmented",
        )
    }
    scores["table_iou"] = (
        table_iou(gt_table, table) if scene.table is not None else float(not gt_table.any())
    )
    if original.organized:  # boundaries are the image's: organized scans only
        scores.update(boundary_scores(_image(original, gt), _image(original, pred), seg["matched"]))
    # Grasps are scored per thing to pick up: a tin and its lid, two segments, are one object
    # (matched one-to-one to the predictions, as the segments are).
    objects = gt_physical_objects(original.labels)
    scores["n_gt_objects"] = len(np.unique(objects[objects > 0]))
    scores.update(
        _grasp_scores(
            scene,
            original,
            objects,
            segmentation_scores(objects, pred)["matched"],
            config,
            ungraspable=_ungraspable(sidecar),
        )
    )
    return scores


def _simulated(scene, sidecar: dict, config, path: Path) -> dict[str, Any]:
    """Every grasp of the scene tried in the simulator on its ground truth."""
    from topgrasp.sim.results import attempts_of, summary, tried
    from topgrasp.sim.scene import Truth

    attempts = attempts_of(
        [(o.id, o.grasps) for o in scene.objects or ()], config["grasp"].clearance
    )
    from topgrasp.io.results import sidecar_of

    where = str(sidecar_of(path))
    rows = tried(Truth(sidecar, where), attempts, config.gripper, config.sim)
    return {"grasps": rows, "summary": summary(rows)}


def check_simulate(simulate: bool) -> None:
    """ConfigError, before any scan runs, when --simulate has no simulator to run."""
    if simulate:
        from topgrasp.sim.trial import require_mujoco

        try:
            require_mujoco()
        except ConfigError as e:
            raise ConfigError(naming=lambda n, e=e: f"{n('simulate')}: {e}") from None


def _ground_truth(path: Path) -> dict | None:
    """The scan's ground-truth sidecar `<stem>.gt.json` (topgrasp synth writes one), or None
    when there is none. One that cannot be read is an InputError: scoring without it would
    silently change the grasp scores."""
    from topgrasp.io.jsonfile import read_json
    from topgrasp.io.results import sidecar_of

    sidecar = sidecar_of(path)
    if not sidecar.is_file():
        return None
    doc = read_json(sidecar)
    return doc if isinstance(doc, dict) else None


def _ungraspable(sidecar: dict | None) -> set[int]:
    """The grasp scores' object ids (label // 10) of the sidecar's objects with
    `graspable: false`: wider than any gripper opens (a book, a tray, a board)."""
    objects = (sidecar or {}).get("objects") or []
    return {
        int(o["label"]) // 10
        for o in objects
        if isinstance(o, dict) and o.get("graspable") is False and "label" in o
    }


def _image(cloud, values: np.ndarray) -> np.ndarray:
    """(height, width) image of per-point `values` of an organized cloud (0 where none)."""
    image = np.zeros(cloud.width * cloud.height, dtype=values.dtype)
    image[cloud.index] = values
    return image.reshape(cloud.height, cloud.width)


def _grasp_scores(
    scene, original, gt, matched, config, ungraspable: set[int] = frozenset()
) -> dict[str, Any]:
    """Coverage: the share of GT objects (`gt`: ids per original point) whose matched
    prediction got a grasp, over the objects a top grasp can take (the ids in `ungraspable`,
    wider than any gripper opens, are left out; they still count for segmentation).
    Validity: the share of the matched predictions' top-ranked grasps (an ungraspable
    object's too, should it get one) with both contacts on that GT object, an opening within
    the gripper's, fingers and hand free of every other point of the scan (table, other
    objects), in force closure at mu = 0.5 (recomputed on the GT object's points' centre)."""
    from topgrasp.algorithms.collision import collisions, gripper_boxes
    from topgrasp.algorithms.columns import in_box
    from topgrasp.algorithms.grasp_metrics import force_closure

    gripper = config.gripper
    objects = {obj.id: obj for obj in scene.objects or ()}
    present = set(np.unique(gt[gt > 0]).tolist())
    left_out = present & set(ungraspable)
    n_gt = len(present - left_out)
    covered = grasped = valid = 0
    for gt_id, pred_id, f in matched:
        obj = objects.get(pred_id - 1)
        if obj is None or f <= 0 or not obj.grasps:
            continue
        covered += gt_id not in left_out
        grasped += 1
        g = obj.grasps[0]
        # Only the points this near the centre can decide: the gripper's boxes and the balls
        # of CONTACT_RADIUS about the contacts lie within `reach` of it. (x 1.001: the
        # grasp's axes are unit and orthogonal only to 1e-6, see collision.py.) NaN rows
        # are in no box.
        boxes = np.linalg.norm(np.abs(gripper_boxes(gripper, g.width, g.depth)).max(axis=(0, 1)))
        contacts = np.abs(g.contacts - g.center).max() + CONTACT_RADIUS
        reach = 1.001 * max(boxes, contacts)
        near = np.flatnonzero(in_box(original.points, g.center - reach, g.center + reach))
        near = near[original.labels[near] > 0]  # the table and the objects
        points = np.take(original.points, near, axis=0)
        mine = gt[near] == gt_id
        own, others = points[mine], points[~mine]
        on_object = all(_near_any(own, contact, CONTACT_RADIUS) for contact in g.contacts)
        fits = gripper.min_opening <= g.width <= gripper.max_opening
        free = (
            collisions(
                others,
                g.center[None],
                g.approach[None],
                g.closing[None],
                np.array([g.width]),
                np.array([g.depth]),
                gripper,
                clearance=0.0,
            )[0]
            == 0
        )
        closes = bool(force_closure(g.contacts, -g.normals, 0.5))
        valid += bool(on_object and fits and free and closes)
    return {
        "grasp_coverage": covered / n_gt if n_gt else 1.0,
        "grasp_validity": valid / grasped if grasped else (1.0 if not n_gt else 0.0),
        "n_ungraspable": len(left_out),
    }


def _near_any(points: np.ndarray, center: np.ndarray, radius: float) -> bool:
    """Whether one of (N, 3) `points` lies within `radius` of `center` (distances summed as
    a cKDTree sums them: `row_norms`), testing only those in the cube about it."""
    from topgrasp.algorithms.columns import in_box, row_norms

    d = points[in_box(points, center - radius, center + radius)] - center
    return bool((row_norms(d) <= radius).any())


EXECUTORS = ("process", "dask")


def check_executor(workers: int, executor: str, scheduler: str | None) -> None:
    """ConfigError for `run_eval` arguments that cannot run (the CLI calls it up front)."""
    if workers < 1:
        raise ConfigError(naming=lambda n: f"{n('workers')} {workers}: at least 1")
    if executor not in EXECUTORS:
        raise ConfigError(
            naming=lambda n: f"{n('executor')} {executor!r}: expected one of {', '.join(EXECUTORS)}"
        )
    if (executor == "dask") != (scheduler is not None):
        raise ConfigError(
            naming=lambda n: (
                f"{n('scheduler')} goes with {n('executor')} dask, "
                f"and {n('executor')} dask needs {n('scheduler')} "
                f"ADDRESS"
            )
        )


def check_noise(seeds: int, sigma: float) -> None:
    """ConfigError for noise-stability arguments that cannot run."""
    if seeds < 0:
        raise ConfigError(naming=lambda n: f"{n('noise_seeds')} {seeds}: 0 (off) or more")
    if not (np.isfinite(sigma) and sigma >= 0):
        raise ConfigError(naming=lambda n: f"{n('noise_sigma')} {sigma}: metres, 0 or more")


def run_eval(
    folder: str | Path,
    config,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    executor: str = "process",
    scheduler: str | None = None,
    noise_seeds: int = 0,
    noise_sigma: float = NOISE_SIGMA,
    simulate: bool = False,
) -> dict[str, Any]:
    """The report of `config` over every scan under `folder` (rows in path order).

    executor "process" runs `workers` local processes (1: in this one); "dask" sends each scan
    to the dask.distributed cluster at `scheduler`. Every scan is scored on its own, so the
    report is the same whichever runs it (the timings aside). With `noise_seeds` > 0 each
    scan also runs on that many noisy copies (`noise_sigma` metres along the rays) and its row
    gets `stability`, the report the pooled `stability` (eval/stability.py). With `simulate`
    every scan with a ground-truth sidecar gets `sim`, every grasp tried in the physics
    simulator, and the report the pooled `sim` (sim/results.py's summary).
    """
    from topgrasp.eval import stability
    from topgrasp.eval.segmentation import dataset_scores

    check_executor(workers, executor, scheduler)
    check_noise(noise_seeds, noise_sigma)
    check_simulate(simulate)
    extra = {"noise_seeds": noise_seeds, "noise_sigma": noise_sigma, "simulate": simulate}
    root = Path(folder)
    scans = find_scans(root)
    if not scans:
        raise InputError(f"{folder}: no .ply or .pcd scan below it")
    progress = progress or (lambda done, total: None)
    if executor == "dask":
        rows = _on_dask(scans, root, config, scheduler, progress, extra)
    elif workers <= 1:
        rows = []
        for path in scans:
            rows.append(evaluate_scan(path, root, config, **extra))
            progress(len(rows), len(scans))
    else:
        with scan_processes(workers) as pool:
            futures = [pool.submit(evaluate_scan, p, root, config, **extra) for p in scans]
            try:
                for k, _ in enumerate(as_completed(futures)):
                    progress(k + 1, len(scans))
            except BaseException:  # a stop signal: the scans not started yet never start
                pool.shutdown(wait=False, cancel_futures=True)
                raise
            rows = [f.result() for f in futures]
    scored = [{**r["scores"], "category": r["category"]} for r in rows if "scores" in r]
    # a score a scan lacks (boundaries of an unorganized scan) is averaged over those with it
    summary = (
        dataset_scores([{k: r.get(k) for k in SCORE_KEYS + ("category",)} for r in scored])
        if scored
        else {}
    )
    report = {
        "schema": SCHEMA,
        "version": VERSION,
        "generator": f"topgrasp {__version__}",
        "dataset": str(root),
        "config": config.as_dict(),
        "n_scans": len(rows),
        "n_scored": len(scored),
        "failures": [r for r in rows if "error" in r],
        "summary": summary,
        "scans": rows,
    }
    if noise_seeds > 0:
        report["stability"] = stability.summary(rows, noise_sigma, noise_seeds)
    if simulate:
        report["sim"] = _pooled_sim(rows)
    return report


def _pooled_sim(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Every scan's simulated grasps pooled, overall and per category."""
    from topgrasp.sim.results import summary

    simulated = [(r["category"], g) for r in rows if "sim" in r for g in r["sim"]["grasps"]]
    categories = sorted({c for c, _ in simulated})
    return {
        "summary": summary(g for _, g in simulated),
        "per_category": {c: summary(g for k, g in simulated if k == c) for c in categories},
    }


def _on_dask(scans, root, config, scheduler, progress, extra) -> list[dict]:
    """Rows computed on a running dask.distributed cluster (its workers need topgrasp and
    must see the scans at the same paths, e.g. on a shared file system)."""
    try:
        from distributed import Client, as_completed as completed
    except ImportError:
        raise ConfigError(
            naming=lambda n: (
                f"{n('executor')} dask needs dask.distributed: pip install 'topgrasp[dask]'"
            )
        ) from None
    try:
        client = Client(scheduler, timeout=DASK_CONNECT_SECONDS)
    except (OSError, TimeoutError) as e:
        raise InputError(
            naming=lambda n, e=e: f"{n('scheduler')} {scheduler}: no dask scheduler there ({e})"
        ) from None
    with client:
        check_worker_versions(client, scheduler)
        # pure=False: two scans with the same path and config still run (never deduplicated)
        futures = client.map(evaluate_scan, scans, root=root, config=config, pure=False, **extra)
        for k, _ in enumerate(completed(futures)):
            progress(k + 1, len(scans))
        return client.gather(futures)


def check_worker_versions(client, scheduler: str) -> None:
    """ConfigError, before any scan is sent, unless every worker imports the topgrasp version
    this process runs: a worker with another version scores the scans with other stages and
    defaults, and the report would mix two pipelines without a word.

    Compares topgrasp.__version__ (what `client.get_versions(packages=["topgrasp"])` would
    not: that reads the installed package's metadata, which a checkout on PYTHONPATH does not
    change). The probe is defined here, inside the function, so that cloudpickle sends it by
    value: a worker whose topgrasp lacks this module still runs it.
    """
    import topgrasp

    def probe():
        import topgrasp as worker_topgrasp

        return worker_topgrasp.__version__

    found = client.run(probe, on_error="return")
    other = {
        address: (
            "no topgrasp"
            if isinstance(v, ImportError)
            else f"error {type(v).__name__}"
            if isinstance(v, BaseException)
            else v
        )
        for address, v in sorted(found.items())
        if v != topgrasp.__version__
    }
    if other:
        shown = ", ".join(f"{a} has {v}" for a, v in list(other.items())[:3])
        raise ConfigError(
            naming=lambda n: (
                f"{n('scheduler')} {scheduler}: {len(other)} of "
                f"{len(found)} workers do not run topgrasp "
                f"{topgrasp.__version__} ({shown}"
                f"{', ...' if len(other) > 3 else ''}); install "
                f"the same version on every worker"
            )
        )


def _bad_bar(bar: str, why: str) -> ConfigError:
    return ConfigError(naming=lambda n: f"{n('bars')} {bar!r}: {why}")


def parse_bars(bars: list[str]) -> list[tuple[str, float]]:
    """`bars` ("METRIC=VALUE": the CLI's --fail-under) as (metric, value), validated before
    anything runs."""
    parsed = []
    for bar in bars:
        name, sep, value = bar.partition("=")
        if not sep or name not in SCORE_KEYS:
            raise _bad_bar(bar, f"expected METRIC=VALUE with METRIC one of {', '.join(SCORE_KEYS)}")
        try:
            parsed.append((name, float(value)))
        except ValueError:
            raise _bad_bar(bar, f"{value!r} is not a number") from None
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
    lines = [
        f"# topgrasp eval: {report['dataset']}",
        "",
        f"{report['n_scans']} scans, {report['n_scored']} with ground truth, "
        f"{len(report['failures'])} failed.",
        "",
        "| " + " | ".join(SCORE_KEYS) + " |",
        "|" + "---|" * len(SCORE_KEYS),
        "| " + " | ".join(_fmt(overall.get(k)) for k in SCORE_KEYS) + " |",
        "",
    ]
    left_out = [
        (r["path"], r["scores"].get("n_ungraspable", 0))
        for r in report["scans"]
        if r.get("scores", {}).get("n_ungraspable")
    ]
    if left_out:
        lines += [
            f"Left out of grasp coverage as no top grasp can take them (`graspable: "
            f"false` in the scan's ground-truth sidecar): "
            f"{sum(n for _, n in left_out)} objects in {len(left_out)} scans ("
            + ", ".join(f"{path} {n}" for path, n in left_out)
            + ").",
            "",
        ]
    categories = report["summary"].get("per_category", {})
    if categories:
        lines += [
            "## Per category",
            "",
            "| category | scans | " + " | ".join(SCORE_KEYS) + " |",
            "|---|---|" + "---|" * len(SCORE_KEYS),
        ]
        lines += [
            f"| {name} | {v['n_scenes']} | " + " | ".join(_fmt(v.get(k)) for k in SCORE_KEYS) + " |"
            for name, v in sorted(categories.items())
        ]
        lines.append("")
    if figures:
        lines += ["## Figures", ""]
        for name in figures:  # a paragraph each: side by side they would not fit
            lines += [f"![{Path(name).stem}]({name})", ""]
    times = stage_seconds(report)
    if times:
        lines += [
            "## Time per stage",
            "",
            "| stage | scans | mean ms | median ms |",
            "|---|---|---|---|",
        ]
        lines += [
            f"| {stage} | {len(t)} | {np.mean(t) * 1000:.1f} | {np.median(t) * 1000:.1f} |"
            for stage, t in times.items()
        ]
        total = [r["seconds"] for r in report["scans"] if "seconds" in r]
        lines += [
            f"| total | {len(total)} | {np.mean(total) * 1000:.1f} | "
            f"{np.median(total) * 1000:.1f} |",
            "",
        ]
    lines += _stability_markdown(report)
    lines += _sim_markdown(report)
    scored = sorted(
        (r for r in report["scans"] if "scores" in r), key=lambda r: r["scores"]["f_measure"]
    )
    lines += [
        "## Scans, worst first",
        "",
        "| scan | F | %75 | objects gt/found | grasps | over/under | ms |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in scored:
        s = r["scores"]
        lines.append(
            f"| {r['path']} | {s['f_measure']:.3f} | {s['share_f75']:.2f} | "
            f"{s['n_gt']}/{s['n_pred']} | {r['n_grasps']} | {s['over_segmented']}/"
            f"{s['under_segmented']} | {r['seconds'] * 1000:.0f} |"
        )
    if report["failures"]:
        lines += ["", "## Failures", ""] + [
            f"- {r['path']}: {r['error']}" for r in report["failures"]
        ]
    return "\n".join(lines) + "\n"


def _sim_markdown(report: dict[str, Any]) -> list[str]:
    """The physics-check section (nothing without --simulate): success per object kind and
    per category, and the failure reasons."""
    sim = report.get("sim")
    if not sim:
        return []

    def rate(part):
        return f"{part['held']}/{part['n']} | {_fmt(part['success'])}"

    summary = sim["summary"]
    lines = [
        "## Physics check",
        "",
        "Every grasp tried in MuJoCo on the scan's ground truth: close, lift, shake along and "
        "about each axis (the config's `sim` section); held when the object stays in the "
        "hand.",
        "",
        "| kind | top-1 held | top-1 share | all held | all share |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {k} | {rate(v['top1'])} | {rate(v['all'])} |" for k, v in summary["kinds"].items()
    ]
    lines += [f"| **all** | {rate(summary['top1'])} | {rate(summary['all'])} |", ""]
    if len(sim["per_category"]) > 1:
        lines += [
            "| category | top-1 held | top-1 share | all held | all share |",
            "|---|---|---|---|---|",
        ]
        lines += [
            f"| {c or '(top)'} | {rate(v['top1'])} | {rate(v['all'])} |"
            for c, v in sim["per_category"].items()
        ]
        lines.append("")
    reasons = ", ".join(f"{k}: {n}" for k, n in summary["reasons"].items())
    return lines + [f"Failed grasps by reason: {reasons}.", ""]


def _stability_markdown(report: dict[str, Any]) -> list[str]:
    """The noise-stability section (nothing without the check): totals, per category, and
    the scans with top grasps, least stable first, with each lost or moved grasp."""
    from topgrasp.eval.stability import STABLE_DEG, STABLE_MM, is_stable

    stability = report.get("stability")
    if not stability:
        return []
    header = "| | scans | top grasps | pairs | stable | share | median mm | median deg | lost |"

    def row(name, part):
        return (
            f"| {name} | {part['n_scans']} | {part['n_grasps']} | {part['n_pairs']} | "
            f"{part['n_stable']} | {_fmt(part['share'])} | {_fmt(part['median_mm'], 1)} | "
            f"{_fmt(part['median_deg'], 1)} | {part['n_lost']} |"
        )

    lines = [
        "## Noise stability",
        "",
        f"Each scan again with {stability['sigma'] * 1000:g} mm of Gaussian noise along "
        f"every point's ray from the sensor, seeds 1 to {stability['seeds']}: a top grasp "
        f"(each object's first) is stable when its counterpart's lies within "
        f"{STABLE_MM:g} mm and {STABLE_DEG:g} degrees (closing axis, sign-free); one lost "
        f"(no counterpart object, or no grasp on it) has moved.",
        "",
        header,
        "|---|---|---|---|---|---|---|---|---|",
    ]
    categories = stability["per_category"]
    if len(categories) > 1:
        lines += [row(name or "(top)", part) for name, part in categories.items()]
    lines += [row("**all**", stability), ""]
    rows = sorted(
        (r for r in report["scans"] if r.get("stability", {}).get("n_pairs")),
        key=lambda r: (r["stability"]["share"], r["path"]),
    )
    if rows:
        lines += [
            "| scan | stable | share | median mm | median deg | moved (object: mm / deg "
            "per seed) |",
            "|---|---|---|---|---|---|",
        ]
        for r in rows:
            st = r["stability"]
            moved = "; ".join(
                f"{o['object']}: "
                + ", ".join(
                    "lost" if mm is None else f"{mm:.1f}/{deg:.0f}"
                    for mm, deg in zip(o["moved_mm"], o["turned_deg"])
                )
                for o in st["objects"]
                if not all(is_stable(mm, deg) for mm, deg in zip(o["moved_mm"], o["turned_deg"]))
            )
            lines.append(
                f"| {r['path']} | {st['n_stable']}/{st['n_pairs']} | "
                f"{_fmt(st['share'])} | {_fmt(st['median_mm'], 1)} | "
                f"{_fmt(st['median_deg'], 1)} | {moved or '-'} |"
            )
        lines.append("")
    return lines


def _fmt(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"
