"""The frame-rate measurements of `make bench` (issue 13): the pipeline next to PCL on a busy
machine, per-stage slowdown under load, cost against scene size, start-up, eval scaling.

A robot's computer runs other processes beside ours, so every speed target is checked twice
in one bench run: on the idle machine and while `Load` keeps every core busy. What a stage
may lose to the load is measured, not assumed: `calibrate()` times a fixed single-threaded
workload idle and loaded, and a stage is "slower than the load explains" when its slowdown
exceeds that factor by more than STAGE_SLOWDOWN.
"""

from __future__ import annotations

import multiprocessing
import statistics
import time
from pathlib import Path

MOSD_SCANS = (
    "boxes/learn0",
    "stacked/learn17",
    "occluded/learn25",
    "cylinders/learn33",
    "cylinders/learn40",
)
PCL_RATIO = 0.33  # in-process detect / PCL anchor, idle and loaded, on every scene
STAGE_SLOWDOWN = 1.5  # a stage loaded / idle, beyond what the load takes from any work
MIN_STAGE_MS = 2.0  # stages faster than this idle are timer noise in a ratio
SCALING = 4.5  # a 4x larger scene costs at most this much more, stage by stage
HELP_RATIO = 4.0  # `topgrasp --help` / `python -c pass`
COMMAND_RATIO = 1.0  # a whole `topgrasp detect` process / a whole PCL anchor process
EVAL_SPEEDUP = 1.8  # eval throughput with 2 workers / with 1
EVAL_PER_SCAN = 1.10  # eval's per-scan seconds / in-process detect on the same scans


def _spin() -> None:
    while True:
        pass


class Load:
    """Every core kept busy by a process of its own (pure Python: no BLAS, no memory
    traffic to speak of), for the `with` block."""

    def __init__(self, processes: int | None = None):
        self.n = processes or multiprocessing.cpu_count()
        self.procs: list[multiprocessing.Process] = []

    def __enter__(self) -> Load:
        context = multiprocessing.get_context("spawn")  # no copy of this process's memory
        self.procs = [context.Process(target=_spin, daemon=True) for _ in range(self.n)]
        for p in self.procs:
            p.start()
        time.sleep(1.0)  # let them start and the scheduler spread them
        return self

    def __exit__(self, *exc) -> None:
        for p in self.procs:
            p.terminate()
        for p in self.procs:
            p.join()


def _work() -> float:
    """A fixed single-threaded workload (seconds), like a stage's Python and numpy mix."""
    import numpy as np

    start = time.perf_counter()
    values = np.arange(200_000, dtype=float)
    for _ in range(40):
        values = np.sqrt(values * 1.0001 + 1.0)
        sum(range(20_000))
    return time.perf_counter() - start


def calibrate(runs: int = 9) -> float:
    """The median time of `_work()` (s) on the machine as it is now."""
    _work()
    return statistics.median(_work() for _ in range(runs))


def mosd_scenes(folder: Path) -> dict[str, tuple[Path, Path]]:
    """The mOSD scans the bench times, as {name: (input for us, input for PCL)}: the same
    PCD for both."""
    out = {}
    for scan in MOSD_SCANS:
        path = folder / f"{scan}.pcd"
        if path.is_file():
            out[f"mosd/{Path(scan).name}"] = (path, path)
        else:
            print(f"bench: skipping mosd/{Path(scan).name}: {path} not found")
    return out


def scaled_scenes(folder: Path) -> dict[int, Path]:
    """The bundled clutter scene rendered at 640x480 and at 1280x960 (4x the points), the
    same objects and camera, as PLY files in `folder`: {pixels: path}."""
    from topgrasp.io.clouds import write_cloud
    from topgrasp.synth.render import BENCH_NOISE, Camera, render_scene
    from topgrasp.synth.scenes import clutter_objects

    out = {}
    for width, height in ((640, 480), (1280, 960)):
        camera = Camera.oblique(0.8, 40.0, width=width, height=height)
        cloud, _ = render_scene(clutter_objects(), camera, BENCH_NOISE, 0, name="clutter")
        path = folder / f"clutter_{width}x{height}.ply"
        write_cloud(path, cloud)
        out[width * height] = path
    return out


def targets(doc: dict) -> list[dict]:
    """Issue 13's targets, from what main() measured: met True/False, or None (not checked)."""
    out = []
    idle, loaded = doc["in_process"], doc.get("loaded", {})
    pcl_idle, pcl_loaded = doc["pcl"].get("scenes", {}), loaded.get("pcl", {})
    for name in doc["frame_rate_scenes"]:
        for phase, ours, pcl in (
            ("idle", idle.get(f"default/{name}"), pcl_idle.get(name)),
            ("loaded", loaded.get("ours", {}).get(name), pcl_loaded.get(name)),
        ):
            check = {
                "name": f"detect in process / PCL anchor, {name}, {phase}",
                "unit": "ratio",
                "limit": PCL_RATIO,
            }
            if ours and pcl:
                value = ours["total_ms"]["median"] / pcl["total_ms"]["median"]
                check.update(
                    value=round(value, 3),
                    met=value <= PCL_RATIO,
                    note=f"{ours['total_ms']['median']:.0f} / {pcl['total_ms']['median']:.0f} ms",
                )
            else:
                check.update(
                    value=None, met=None, note="not checked: no PCL anchor or no loaded phase"
                )
            out.append(check)
    if loaded:
        factor = loaded["calibration"]["factor"]
        limit = round(STAGE_SLOWDOWN * factor, 3)
        worst = None
        for name in doc["frame_rate_scenes"]:
            ours = loaded["ours"].get(name)
            base = idle.get(f"default/{name}")
            if not (ours and base):
                continue
            for stage, ms in ((s, v["median"]) for s, v in ours["stages_ms"].items()):
                before = base["stages_ms"].get(stage, {}).get("median", 0.0)
                if before >= MIN_STAGE_MS and (worst is None or ms / before > worst[0]):
                    worst = (ms / before, f"{name} {stage}: {before:.1f} -> {ms:.1f} ms")
        out.append(
            {
                "name": "no stage slower loaded than idle by more than "
                f"{STAGE_SLOWDOWN} x the load's own factor",
                "unit": "ratio",
                "limit": limit,
                "value": worst and round(worst[0], 3),
                "met": None if worst is None else worst[0] <= limit,
                "note": f"the load slows a fixed workload {factor:.2f}x; worst: "
                f"{worst[1] if worst else '-'}",
            }
        )
    scaling = doc.get("scaling")
    if scaling:
        name, ratio = max(scaling["ratios"].items(), key=lambda kv: kv[1])
        out.append(
            {
                "name": f"every stage linear in points (a {scaling['points_ratio']:.1f}x "
                f"scene at most {SCALING}x)",
                "unit": "ratio",
                "limit": SCALING,
                "value": ratio,
                "met": ratio <= SCALING,
                "note": f"worst: {name}",
            }
        )
    start = doc.get("startup")
    if start:
        out.append(
            {
                "name": f"topgrasp --help <= {HELP_RATIO} x python -c pass",
                "unit": "ratio",
                "limit": HELP_RATIO,
                "value": start["help_ratio"],
                "met": start["help_ratio"] <= HELP_RATIO,
                "note": f"{start['help_s']:.3f} / {start['python_s']:.3f} s",
            }
        )
        out.append(
            {
                "name": "a failing detect fails before heavy imports (<= 1.5 x --help)",
                "unit": "ratio",
                "limit": 1.5,
                "value": start["failing_ratio"],
                "met": start["failing_ratio"] <= 1.5,
                "note": f"{start['failing_s']:.3f} s",
            }
        )
        out.append(
            {
                "name": "the grasps JSON times the write stage",
                "unit": "",
                "limit": None,
                "value": start.get("write_timed"),
                "met": start.get("write_timed"),
            }
        )
        for name, row in start.get("detect_vs_pcl", {}).items():
            out.append(
                {
                    "name": f"whole detect process / whole PCL process, {name}",
                    "unit": "ratio",
                    "limit": COMMAND_RATIO,
                    "value": row["ratio"],
                    "met": row["ratio"] <= COMMAND_RATIO,
                    "note": f"{row['ours_s']:.2f} / {row['pcl_s']:.2f} s",
                }
            )
    ev = doc.get("eval")
    if ev:
        speedup = ev["workers/2"]["scans_per_s"] / ev["workers/1"]["scans_per_s"]
        out.append(
            {
                "name": f"eval: 2 workers >= {EVAL_SPEEDUP} x the throughput of 1",
                "unit": "ratio",
                "limit": EVAL_SPEEDUP,
                "value": round(speedup, 3),
                "met": speedup >= EVAL_SPEEDUP,
            }
        )
        per_scan = ev["per_scan_vs_in_process"]
        out.append(
            {
                "name": f"eval: per-scan cost <= {EVAL_PER_SCAN} x in-process detect",
                "unit": "ratio",
                "limit": EVAL_PER_SCAN,
                "value": per_scan,
                "met": per_scan <= EVAL_PER_SCAN,
                "note": f"1 worker's wall time / the scans' in-process detect() summed "
                f"({ev['in_process_s']:.1f} s)",
            }
        )
    return out


def table(doc: dict):
    """Ours against PCL per scene, idle and loaded (median ms), as a rich Table."""
    from rich.table import Table

    loaded = doc.get("loaded", {})
    factor = loaded.get("calibration", {}).get("factor")
    t = Table(
        title=f"Frame rate: in-process detect() vs PCL, median of {doc['runs']} (ms)",
        title_justify="left",
        caption_justify="left",
        caption=f"loaded: {loaded.get('processes', 0)} busy processes, which slow a "
        f"fixed workload {factor}x"
        if factor
        else "no loaded phase",
    )
    for head in ("scene", "ours idle", "PCL idle", "ratio", "ours loaded", "PCL loaded", "ratio"):
        t.add_column(head, justify="left" if head == "scene" else "right")

    def cells(ours, pcl):
        if not ours:
            return ["-", "-", "-"]
        o = ours["total_ms"]["median"]
        if not pcl:
            return [f"{o:.0f}", "-", "-"]
        c = pcl["total_ms"]["median"]
        return [f"{o:.0f}", f"{c:.0f}", f"{o / c:.2f}"]

    for name in doc["frame_rate_scenes"]:
        t.add_row(
            name,
            *cells(
                doc["in_process"].get(f"default/{name}"), doc["pcl"].get("scenes", {}).get(name)
            ),
            *cells(loaded.get("ours", {}).get(name), loaded.get("pcl", {}).get(name)),
        )
    return t
