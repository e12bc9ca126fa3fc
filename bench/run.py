"""topgrasp benchmark: `make bench`, or `python bench/run.py [--runs N]` (see bench/README.md).

Measures, on the shared benchmark scenes:
  1. the pipeline in-process (per stage and total), default config and configs/seed-pcl.yaml;
  2. the whole `topgrasp detect` command (wall time, peak RSS) and `topgrasp --help`;
  3. the PCL C++ anchor (bench/pcl_anchor.sh), interleaved run by run with (1);
  4. candidate scoring: the `grasp` stage's work for one object (method 'antipodal'), per
     object, and the `quality` stage per grasp;
  5. 20-fold cross-validation of LWR (issue 4), and `topgrasp eval` throughput over the
     mOSD learn set with 1 and 2 workers;
then writes bench/results/bench.json, prints tables and whether each target is met.
Exit code 0 unless something crashed (a missing anchor or a missed target is not a crash).
"""

from __future__ import annotations

import argparse
import datetime
import gc
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

import frame_rate

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT.parent / "shared" / "data" / "bench"
MOSD_LEARN = ROOT.parent / "shared" / "data" / "real" / "mosd" / "learn"
RESULTS = ROOT / "bench" / "results" / "bench.json"
ANCHOR_SCRIPT = ROOT / "bench" / "pcl_anchor.sh"
# The console script of the interpreter running us (.venv for `make bench`); not resolved,
# since resolving a venv's python symlink would leave the venv.
TOPGRASP = Path(sys.executable).parent / "topgrasp"

SCENES = ("clutter_s1", "simple_s1")
HELP_TARGET_S = 0.3
GRASP_TARGET_MS = 5.0  # candidate scoring, per object: the slowest object's median

# Our stages next to the anchor's, for the side-by-side table: each row sums the stages on
# either side (e.g. PCL times the table's removal and the k-d tree build as stages of their
# own; our `table` and `cluster` stages include that work).
PAIRS = (
    ("load / read", ("load",), ("read",)),
    ("crop / zfilter", ("crop",), ("zfilter",)),
    ("denoise", ("denoise",), ()),
    ("downsample / voxel", ("downsample",), ("voxel",)),
    ("table (+ remove_table)", ("table",), ("table", "remove_table")),
    ("cluster (+ kdtree_build)", ("cluster",), ("kdtree_build", "cluster")),
    ("top_surface / top_planes", ("top_surface",), ("top_planes",)),
    ("hull", ("hull",), ("hull",)),
    ("grasp + quality / grasp_metrics", ("grasp", "quality"), ("grasp_metrics",)),
)


def summary(values: list[float]) -> dict:
    """Median, min, max and the samples themselves (ms or s, as given), rounded for JSON."""
    return {
        "median": round(statistics.median(values), 3),
        "min": round(min(values), 3),
        "max": round(max(values), 3),
        "samples": [round(v, 3) for v in values],
    }


def summarize_runs(runs: list[dict]) -> dict:
    """Per-run {total, stages} dicts -> statistics of the total and of each stage (ms)."""
    names = list(runs[0]["stages"])
    return {
        "runs": len(runs),
        "total_ms": summary([r["total"] for r in runs]),
        "stages_ms": {n: summary([r["stages"].get(n, 0.0) for r in runs]) for n in names},
        **{k: v for k, v in runs[-1].items() if k not in ("total", "stages")},
    }


# ----------------------------------------------------------------------------- our pipeline


def run_ours(path: Path, config) -> dict:
    """One in-process detect(): wall total and per-stage times (ms), plus what it found."""
    from topgrasp.pipeline import detect

    # The previous run's garbage is not this run's cost: collect it before starting the clock.
    gc.collect()
    start = time.perf_counter()
    scene = detect(path, config)
    total = time.perf_counter() - start
    objects = scene.objects or ()
    return {
        "total": total * 1e3,
        "stages": {r.name: r.seconds * 1e3 for r in scene.history},
        "status": scene.status,
        "n_objects": len(objects),
        "n_grasps": sum(len(o.grasps) for o in objects),
    }


# ------------------------------------------------------------------- grasp, per object


def bench_grasp(path: Path, config, runs: int) -> dict:
    """Candidate scoring for one object, timed object by object, and `quality` per grasp.

    The scene is run through 'hull' (stages_through) once. Then, `runs` times after one discarded
    warm-up round: the per-scene `reachable` points built as `grasp.run()` builds them (timed
    as `setup_ms`, apart), `antipodal_grasps()` for each object with an outline (what
    `grasp.run()` does per object with method 'antipodal'), the whole `grasp` stage, and
    `quality.run()` on the scene after it. Objects take turns within a round, so a burst of
    load from elsewhere spreads over all of them. gc.collect() runs before each round.
    """
    import numpy as np
    import shapely

    from topgrasp.algorithms.grasps import antipodal_grasps, reachable_points, table_middle
    from topgrasp.io.scene_file import raw_scene
    from topgrasp.pipeline import Context, run_stages, stages_through
    from topgrasp.stages import grasp, quality

    ctx = Context(config)
    grasp_cfg, quality_cfg, gripper = config["grasp"], config["quality"], config.gripper
    scene = run_stages(raw_scene(path), stages_through("hull"), ctx)
    if scene.status != "ok":
        return {"status": scene.status, "objects": []}
    points, options = scene.cloud.points, grasp.antipodal_options(grasp_cfg)

    objects = [o for o in scene.objects if o.top is not None and o.top.outline is not None]
    times = {o.id: [] for o in objects}
    setup, stage, qual, per_grasp = [], [], [], []
    found = {}
    for round_ in range(runs + 1):  # round 0: warm-up, discarded
        gc.collect()
        start = time.perf_counter()
        reachable = reachable_points(points, scene.table, scene.objects, grasp_cfg.clearance)
        middle = table_middle(points, scene.table)
        setup_ms = (time.perf_counter() - start) * 1e3
        for obj in objects:
            start = time.perf_counter()
            found[obj.id] = antipodal_grasps(
                points, scene.table, obj, reachable, middle, gripper, **options
            )
            elapsed = (time.perf_counter() - start) * 1e3
            if round_:
                times[obj.id].append(elapsed)
        start = time.perf_counter()
        after = grasp.run(scene, grasp_cfg, ctx)
        stage_ms = (time.perf_counter() - start) * 1e3
        start = time.perf_counter()
        quality.run(after, quality_cfg, ctx)
        quality_ms = (time.perf_counter() - start) * 1e3
        n_grasps = sum(len(o.grasps) for o in after.objects)
        if round_:
            setup.append(setup_ms)
            stage.append(stage_ms)
            qual.append(quality_ms)
            if n_grasps:
                per_grasp.append(quality_ms / n_grasps)

    # What we timed must be what the stage does: same grasps (or the same failure) per object.
    by_id = {o.id: o for o in after.objects}
    mismatched = []
    for obj in objects:
        ours, theirs = found[obj.id], by_id[obj.id]
        if isinstance(ours, tuple):
            same = len(ours) == len(theirs.grasps) and all(
                np.allclose(a.contacts, b.contacts) and np.isclose(a.score, b.score)
                for a, b in zip(ours, theirs.grasps)
            )
        else:
            same = theirs.status == f"no_grasp: {ours.reason}"
        if not same:
            mismatched.append(obj.id)

    rows = []
    for obj in objects:
        ours = found[obj.id]
        rows.append(
            {
                "id": obj.id,
                "n_points": int(len(obj.index)),
                "outline_vertices": int(shapely.get_num_coordinates(obj.top.outline)),
                "n_grasps": len(ours) if isinstance(ours, tuple) else 0,
                "status": "ok" if isinstance(ours, tuple) else f"no_grasp: {ours.reason}",
                "ms": summary(times[obj.id]),
            }
        )
    medians = [r["ms"]["median"] for r in rows]
    worst = max(rows, key=lambda r: r["ms"]["median"]) if rows else None
    return {
        "status": "ok",
        "runs": runs,
        "method_timed": "antipodal",
        "config_method": grasp_cfg.method,
        "n_objects": len(rows),
        "objects": rows,
        "median_of_object_medians_ms": round(statistics.median(medians), 3) if rows else None,
        "max_of_object_medians_ms": worst and worst["ms"]["median"],
        "worst_object": worst and worst["id"],
        "setup_ms": summary(setup),
        "grasp_stage_ms": summary(stage),
        "quality_stage_ms": summary(qual),
        "quality_per_grasp_ms": summary(per_grasp) if per_grasp else None,
        "n_grasps": n_grasps,
        "mismatched_objects": mismatched,
    }


# ------------------------------------------------------------------------------ PCL anchor


class AnchorError(Exception):
    pass


def build_anchor() -> Path:
    """The anchor's binary, built (and PCL installed) by bench/pcl_anchor.sh if needed."""
    # stderr is not captured: a first build (maybe an apt-get install) says what it is doing.
    proc = subprocess.run(
        ["bash", str(ANCHOR_SCRIPT)], stdout=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL
    )
    binary = Path(proc.stdout.strip().splitlines()[-1]) if proc.stdout.strip() else None
    if proc.returncode or binary is None or not binary.is_file():
        raise AnchorError(f"bench/pcl_anchor.sh exited {proc.returncode} (its messages above)")
    return binary


def run_pcl(binary: Path, pcd: Path) -> dict:
    """One anchor process, `--voxel --repeat 1`: its own discarded warm-up, then one timed run."""
    argv = [str(binary), str(pcd), "--voxel", "--repeat", "1"]
    try:
        proc = subprocess.run(
            argv, capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL
        )
    except subprocess.TimeoutExpired:
        raise AnchorError(f"{' '.join(argv)}: timed out") from None
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")), None)
    if proc.returncode or line is None:
        tail = (proc.stderr.strip().splitlines() or [""])[-1]
        raise AnchorError(
            f"{' '.join(argv)} exited {proc.returncode} without a RESULT line {tail!r}"
        )
    doc = json.loads(line[len("RESULT ") :])
    ms = doc["median_ms"]
    return {
        "total": ms["total"],
        "stages": {k: v for k, v in ms.items() if k != "total"},
        "n_points": doc["n_points"],
        "n_after_filter": doc["n_after_filter"],
        "n_clusters": doc["n_clusters"],
        "n_grasps": doc["n_grasps"],
    }


# ------------------------------------------------------------------------- whole commands

# Spawns argv, waits for it, prints {"wall", "rss_kib", "status"} as JSON. It runs in its own
# small interpreter because a child's ru_maxrss starts at the peak RSS of the process that
# spawned it (Linux carries the pre-exec address space's high-water mark over exec): spawned
# from this process, with Open3D loaded, even `topgrasp --help` would show ~215 MiB.
# The kernel's rusage comes from os.wait4, for this very child: a getrusage(RUSAGE_CHILDREN)
# delta cannot give it, since ru_maxrss there is the largest child so far, not a sum.
LAUNCHER = """
import json, os, sys, time
start = time.perf_counter()
pid = os.posix_spawn(sys.argv[1], sys.argv[1:], os.environ)
_, status, usage = os.wait4(pid, 0)
wall = time.perf_counter() - start
print(json.dumps({"wall": wall, "rss_kib": usage.ru_maxrss, "status": status}))
"""


def run_command(argv: list[str]) -> dict:
    """Wall time (s), peak RSS (MiB) and exit code of one run of argv (argv[0]: a path)."""
    with tempfile.TemporaryFile() as err:
        # The child's stdout is the launcher's: discard it by sending its own output to err
        # and reading the launcher's JSON line back from the end of the file.
        proc = subprocess.run(
            [sys.executable, "-c", LAUNCHER, *argv],
            cwd=ROOT,
            stdin=subprocess.DEVNULL,
            stdout=err,
            stderr=err,
        )
        err.seek(0)
        lines = err.read().decode(errors="replace").strip().splitlines()
    try:
        res = json.loads(lines[-1])
    except (IndexError, ValueError):
        raise RuntimeError(
            f"launcher for {argv} failed (exit {proc.returncode}): {lines[-3:]}"
        ) from None
    return {
        "wall": res["wall"],
        "rss_mib": res["rss_kib"] / 1024,
        "exit": os.waitstatus_to_exitcode(res["status"]),
        "last_output": lines[-2] if len(lines) > 1 else "",
    }


def bench_command(argv: list[str], runs: int, ok_codes=(0,)) -> dict:
    """One discarded warm-up (page cache, .pyc files), then `runs` timed runs."""
    run_command(argv)
    results = [run_command(argv) for _ in range(runs)]
    bad = [r for r in results if r["exit"] not in ok_codes]
    return {
        "argv": [Path(argv[0]).name] + argv[1:],
        "runs": runs,
        "wall_s": summary([r["wall"] for r in results]),
        "max_rss_mib": summary([r["rss_mib"] for r in results]),
        "exit_codes": sorted({r["exit"] for r in results}),
        "failed": (bad[0]["last_output"] or f"exit {bad[0]['exit']}") if bad else None,
    }


# --------------------------------------------------------------------------------- machine


def git(*args: str) -> str:
    try:
        # --no-optional-locks: `git status` must not even refresh the index (read-only).
        return subprocess.run(
            ["git", "--no-optional-locks", *args],
            cwd=ROOT,
            text=True,
            capture_output=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def machine() -> dict:
    cpu = ""
    try:
        cpu = next(
            line.split(":", 1)[1].strip()
            for line in open("/proc/cpuinfo")
            if line.startswith("model name")
        )
    except (OSError, StopIteration):
        cpu = platform.processor()

    def version(dist):
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return None

    return {
        "nproc": os.cpu_count(),
        "cpu_model": cpu,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": version("numpy"),
        "open3d": version("open3d"),
        "topgrasp": version("topgrasp"),
    }


# ------------------------------------------------------------------------------------ main


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--runs",
        type=int,
        default=int(os.environ.get("BENCH_RUNS", 7)),
        help="timed in-process runs per scene and config (default 7, or $BENCH_RUNS)",
    )
    parser.add_argument(
        "--cmd-runs",
        type=int,
        default=5,
        help="timed runs of `topgrasp detect` per scene (default 5)",
    )
    parser.add_argument(
        "--help-runs", type=int, default=10, help="timed runs of `topgrasp --help` (default 10)"
    )
    parser.add_argument(
        "--grasp-runs",
        type=int,
        default=21,
        help="timed rounds of candidate scoring, per object (default 21)",
    )
    parser.add_argument(
        "--eval-runs",
        type=int,
        default=3,
        help="timed eval runs over the mOSD learn set per worker count (default 3)",
    )
    parser.add_argument("--no-pcl", action="store_true", help="skip the PCL anchor")
    parser.add_argument("-o", "--output", type=Path, default=RESULTS, help="JSON results file")
    args = parser.parse_args(argv)
    if min(args.runs, args.cmd_runs, args.help_runs, args.grasp_runs, args.eval_runs) < 1:
        parser.error("run counts must be >= 1")

    if not TOPGRASP.is_file():
        sys.exit(
            f"bench: {TOPGRASP} not found: install the package into this interpreter's "
            f"environment (pip install -e .)"
        )
    from topgrasp.config import resolve

    started = time.perf_counter()
    # Tracked files with uncommitted changes (others' work in progress is measured too).
    dirty = [
        ln.split(None, 1)[-1]
        for ln in git("status", "--porcelain", "--untracked-files=no").splitlines()
    ]
    doc = {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "commit": git("rev-parse", "HEAD"),
        "dirty": bool(dirty),
        "dirty_files": dirty,
        "machine": machine(),
        "loadavg_start": [round(x, 2) for x in os.getloadavg()],
        "runs": args.runs,
        "cmd_runs": args.cmd_runs,
        "help_runs": args.help_runs,
        "grasp_runs": args.grasp_runs,
        "eval_runs": args.eval_runs,
    }

    scenes = {}
    for name in SCENES:
        ply, pcd = DATA / f"{name}.ply", DATA / f"{name}.pcd"
        if ply.is_file():
            scenes[name] = (ply, pcd)
        else:
            print(f"bench: skipping {name}: {ply} not found")
    doc["skipped_scenes"] = [n for n in SCENES if n not in scenes]

    # The anchor, built first so that a 25 s compile does not sit between timed runs.
    anchor, doc["pcl"] = None, {"available": False, "reason": "skipped (--no-pcl)"}
    if not scenes:
        doc["pcl"]["reason"] = "skipped: no benchmark scenes"
    elif not args.no_pcl:
        try:
            anchor = build_anchor()
            doc["pcl"] = {
                "available": True,
                "binary": str(anchor),
                "args": "--voxel --repeat 1 (one process per timed run)",
            }
        except AnchorError as e:
            print(f"bench: PCL anchor unavailable, reporting our numbers only: {e}")
            doc["pcl"] = {"available": False, "reason": str(e)}

    # The frame-rate targets' scenes: the bench's and five mOSD Kinect scans (one PCD for both).
    frame = {**scenes, **(frame_rate.mosd_scenes(MOSD_LEARN) if MOSD_LEARN.is_dir() else {})}
    doc["frame_rate_scenes"] = list(frame)

    # 1 + 3: in-process, default config, interleaved with the anchor so both see the same
    # machine load (other people's tests, builds): ours, PCL, ours, PCL, ...
    default = resolve()
    # The default without its crease search (cluster.crease_angle), in the same loop: what
    # cutting touching objects apart costs, measured side by side.
    plain = resolve(None, ["cluster.crease_angle=null"])
    doc["configs"] = {"default": default.as_dict(), "no-creases": plain.as_dict()}
    doc["in_process"], doc["pcl"]["scenes"] = {}, {}
    for name, (ply, pcd) in frame.items():
        print(f"bench: {name}, default config{' vs PCL' if anchor else ''} ...", flush=True)
        configs = [default] + ([plain] if name in scenes else [])
        ours, pcl, anchor = interleaved(ply, pcd, configs, anchor, args.runs, doc)
        doc["in_process"][f"default/{name}"] = {
            "config": "default",
            "scene": name,
            **summarize_runs(ours[0]),
        }
        if name in scenes:
            doc["in_process"][f"no-creases/{name}"] = {
                "config": "no-creases",
                "scene": name,
                **summarize_runs(ours[1]),
            }
        if pcl:
            doc["pcl"]["scenes"][name] = summarize_runs(pcl)
            doc["pcl"]["scenes"][name]["side_by_side_ms"] = side_by_side(ours[0], pcl)

    # The same while every core is kept busy, as on a robot's computer.
    print("bench: again with every core loaded ...", flush=True)
    calibration = {"idle_s": frame_rate.calibrate()}
    loaded = {"ours": {}, "pcl": {}}
    with frame_rate.Load() as load:
        calibration["loaded_s"] = frame_rate.calibrate()
        for name, (ply, pcd) in frame.items():
            print(f"bench: {name}, loaded ...", flush=True)
            ours, pcl, anchor = interleaved(ply, pcd, [default], anchor, args.runs, doc)
            loaded["ours"][name] = summarize_runs(ours[0])
            if pcl:
                loaded["pcl"][name] = summarize_runs(pcl)
    calibration["factor"] = round(calibration["loaded_s"] / calibration["idle_s"], 3)
    doc["loaded"] = {"processes": load.n, "calibration": calibration, **loaded}

    print("bench: clutter at 640x480 and 1280x960 ...", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        doc["scaling"] = bench_scaling(frame_rate.scaled_scenes(Path(tmp)), default, args.runs)

    # The report's PCL parameters, for reference (no downsampling, so much slower).
    seed_pcl_path = ROOT / "configs" / "seed-pcl.yaml"
    if "simple_s1" in scenes and not seed_pcl_path.is_file():
        print(f"bench: skipping seed-pcl/simple_s1: {seed_pcl_path} not found")
    elif "simple_s1" in scenes:
        print("bench: simple_s1, configs/seed-pcl.yaml ...", flush=True)
        seed_pcl = resolve(seed_pcl_path)
        doc["configs"]["configs/seed-pcl.yaml"] = seed_pcl.as_dict()
        ply = scenes["simple_s1"][0]
        run_ours(ply, seed_pcl)
        runs = [run_ours(ply, seed_pcl) for _ in range(args.runs)]
        doc["in_process"]["seed-pcl/simple_s1"] = {
            "config": "configs/seed-pcl.yaml",
            "scene": "simple_s1",
            **summarize_runs(runs),
        }

    # 4: candidate scoring, object by object (the grasp stage's per-object work), default config.
    doc["grasp_per_object"] = {}
    for name, (ply, _) in scenes.items():
        print(f"bench: {name}, candidate scoring per object ...", flush=True)
        res = bench_grasp(ply, default, args.grasp_runs)
        doc["grasp_per_object"][name] = res
        if res.get("mismatched_objects"):
            print(
                f"bench: {name}: objects {res['mismatched_objects']}: the timed per-object "
                f"calls gave other grasps than the grasp stage (bench_grasp is out of step "
                f"with topgrasp/algorithms/grasps.py)"
            )

    # 2: the whole command, as a user runs it (interpreter start, imports, writing outputs).
    # What the launcher alone weighs: peak RSS figures near this floor mean nothing.
    doc["command_rss_floor_mib"] = round(run_command([shutil.which("true")])["rss_mib"], 1)
    doc["command"] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (ply, _) in scenes.items():
            print(f"bench: topgrasp detect {name} ...", flush=True)
            # Exit 3 (a scene without grasps) is a result, not a failure of the command.
            doc["command"][f"detect/{name}"] = bench_command(
                [str(TOPGRASP), "detect", str(ply), "-o", f"{tmp}/out.json", "-q"],
                args.cmd_runs,
                ok_codes=(0, 3),
            )
    print("bench: topgrasp --help ...", flush=True)
    doc["command"]["help"] = bench_command([str(TOPGRASP), "--help"], args.help_runs)
    doc["startup"] = bench_startup(doc, scenes, anchor, args.help_runs, args.cmd_runs)

    print("bench: learn, 20-fold cross-validation of LWR ...", flush=True)
    doc["learn"] = bench_learn(runs=3)

    print("bench: sim, every grasp of a 14-object scene tried in MuJoCo ...", flush=True)
    doc["sim"] = bench_sim(default, runs=3)

    if MOSD_LEARN.is_dir():
        print(
            f"bench: topgrasp eval {MOSD_LEARN.relative_to(ROOT.parent)}, 1 and 2 workers ...",
            flush=True,
        )
        doc["eval"] = bench_eval(MOSD_LEARN, default, args.eval_runs)
    else:
        print(f"bench: skipping eval throughput: {MOSD_LEARN} not found")

    doc["targets"] = targets(doc) + frame_rate.targets(doc)
    doc["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    doc["bench_seconds"] = round(time.perf_counter() - started, 1)

    args.output.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = args.output.with_suffix(".json.tmp")
    tmp_out.write_text(json.dumps(doc, indent=1) + "\n")
    tmp_out.replace(args.output)  # never a half-written results file

    print_tables(doc)
    print(f"wrote {args.output} ({doc['bench_seconds']} s)")
    failed = [k for k, v in doc["command"].items() if v["failed"]]
    for key in failed:
        print(
            f"bench: `{' '.join(doc['command'][key]['argv'])}` failed: "
            f"{doc['command'][key]['failed']}"
        )
    return 1 if failed else 0


def interleaved(ours_input: Path, pcd: Path, configs: list, anchor, runs: int, doc: dict):
    """`runs` rounds of one in-process run per config, then one anchor run, after a warm-up
    of each config (first-use imports, page cache): per config its runs, the anchor's runs,
    and the anchor (None once it failed, which `doc` records)."""
    for config in configs:
        run_ours(ours_input, config)
    ours, pcl = [[] for _ in configs], []
    for _ in range(runs):
        for runs_of, config in zip(ours, configs):
            runs_of.append(run_ours(ours_input, config))
        if anchor is not None:
            try:
                pcl.append(run_pcl(anchor, pcd))
            except AnchorError as e:
                print(f"bench: PCL anchor failed, dropping it: {e}")
                anchor, pcl = None, []
                doc["pcl"].update(available=False, reason=str(e))
    return ours, pcl, anchor


def bench_scaling(paths: dict[int, Path], config, runs: int) -> dict:
    """Each stage's median ms on the same scene at two resolutions, and their ratios (stages
    taking at least frame_rate.MIN_STAGE_MS on the smaller one, and the total)."""
    small, large = sorted(paths)
    medians = {}
    for pixels in (small, large):
        run_ours(paths[pixels], config)
        done = summarize_runs([run_ours(paths[pixels], config) for _ in range(runs)])
        medians[pixels] = {
            **{n: s["median"] for n, s in done["stages_ms"].items()},
            "total": done["total_ms"]["median"],
        }
    ratios = {
        name: round(medians[large][name] / ms, 3)
        for name, ms in medians[small].items()
        if ms >= frame_rate.MIN_STAGE_MS and name in medians[large]
    }
    return {
        "points_ratio": large / small,
        "stages": list(medians[small]),
        "median_ms": {str(k): {n: round(v, 3) for n, v in m.items()} for k, m in medians.items()},
        "ratios": ratios,
    }


def bench_startup(doc: dict, scenes: dict, anchor, help_runs: int, cmd_runs: int) -> dict:
    """`topgrasp --help` against a bare interpreter; a detect that fails on its input against
    --help; a whole detect process against a whole anchor process doing one pipeline run
    (its process with --repeat 1, less the one timed run it reports: start-up, reading and
    one run, as ours); whether the grasps JSON times the write stage."""
    python = bench_command([sys.executable, "-c", "pass"], help_runs)
    help_s = doc["command"]["help"]["wall_s"]["median"]
    with tempfile.TemporaryDirectory() as tmp:
        failing = bench_command(
            [str(TOPGRASP), "detect", f"{tmp}/missing.ply", "-o", f"{tmp}/out.json", "-q"],
            help_runs,
            ok_codes=(1,),
        )
        out = {
            "python_s": python["wall_s"]["median"],
            "help_s": help_s,
            "help_ratio": round(help_s / python["wall_s"]["median"], 3),
            "failing_s": failing["wall_s"]["median"],
            "failing_ratio": round(failing["wall_s"]["median"] / help_s, 3),
            "detect_vs_pcl": {},
        }
        first = next(iter(scenes.values()))[0] if scenes else None
        if first is not None:
            run_command([str(TOPGRASP), "detect", str(first), "-o", f"{tmp}/g.json", "-q"])
            timed = json.loads(Path(f"{tmp}/g.json").read_text())["timings"]
            out["write_timed"] = any(t["stage"] == "write" for t in timed)
        for name, (_, pcd) in scenes.items():
            if anchor is None:
                break
            ours = doc["command"][f"detect/{name}"]["wall_s"]["median"]
            walls = []
            for _ in range(cmd_runs):
                start = time.perf_counter()
                one_run = run_pcl(anchor, pcd)
                walls.append(time.perf_counter() - start - one_run["total"] / 1e3)
            pcl = statistics.median(walls)
            out["detect_vs_pcl"][name] = {
                "ours_s": ours,
                "pcl_s": round(pcl, 3),
                "ratio": round(ours / pcl, 3),
            }
    return out


EVAL_WORKERS = (1, 2)


def bench_eval(folder: Path, config, runs: int) -> dict:
    """`run_eval` over the folder, as `topgrasp eval` calls it, with 1 and 2 workers taking
    turns (1, 2, 1, 2, ...: both see the same machine load). Wall seconds per whole run
    (worker start-up included: users pay it), scans per second from the median, whether
    every run gave the same scores, and one worker's wall time over the scans' in-process
    detect() times summed."""
    from topgrasp.eval.runner import SCORE_KEYS, find_scans, run_eval

    # What the scans cost as in-process detect() calls, one after the other: eval's own
    # cost per scan (reading, scoring, workers) is what one worker takes beyond this.
    in_process = sum(run_ours(scan, config)["total"] for scan in find_scans(folder)) / 1e3
    times = {w: [] for w in EVAL_WORKERS}
    reports = []
    for _ in range(runs):
        for w in EVAL_WORKERS:
            gc.collect()
            start = time.perf_counter()
            report = run_eval(folder, config, workers=w)
            times[w].append(time.perf_counter() - start)
            reports.append(report)
    untimed = [
        [{k: v for k, v in r.items() if k not in ("seconds", "stages")} for r in rep["scans"]]
        for rep in reports
    ]
    out = {
        "dataset": str(folder),
        "n_scans": reports[0]["n_scans"],
        "n_scored": reports[0]["n_scored"],
        "n_failed": len(reports[0]["failures"]),
        "same_scores": all(u == untimed[0] for u in untimed),
        "scores": {k: reports[0]["summary"].get(k) for k in SCORE_KEYS},
        "in_process_s": round(in_process, 3),
    }
    for w in EVAL_WORKERS:
        wall = summary(times[w])
        out[f"workers/{w}"] = {
            "seconds": wall,
            "scans_per_s": round(out["n_scans"] / wall["median"], 2),
        }
    out["per_scan_vs_in_process"] = round(out["workers/1"]["seconds"]["median"] / in_process, 3)
    return out


LEARN_TARGETS_S = {80: 1.0, 10_000: 30.0}  # issue 4: 20-fold CV of LWR


def bench_learn(runs: int) -> dict:
    """20-fold cross-validation of LWR (standard weights, oracle orientation), median seconds,
    for planar and ellipsoid features: on the shipped 80-grasp set (features included), and
    on 10,000 examples made from it by tiling it with small random rotations (fitting only:
    the features are computed once, as for any fixed data set)."""
    import numpy as np

    from topgrasp.learn.crossval import cross_validate
    from topgrasp.learn.experiment import cross_validation, examples
    from topgrasp.learn.labels import load_dataset
    from topgrasp.learn.settings import LearnSettings

    data = load_dataset(ROOT / "data" / "samples" / "grasp_labels")
    out = {}
    for features in ("planar", "ellipsoid"):
        times = []
        for _ in range(runs):
            start = time.perf_counter()
            cross_validation(data, LearnSettings(features, "lwr", "gaussian", "oracle"))
            times.append(time.perf_counter() - start)
        out[f"{features}/80"] = {"n": len(data), "seconds": summary(times)}
        ex = examples(data, features, "oracle")
        rng = np.random.default_rng(0)
        reps = -(-10_000 // len(data))
        X = np.concatenate([ex.X] * reps)[:10_000]
        y = np.concatenate([ex.y] * reps)[:10_000]
        p = np.concatenate([ex.positions] * reps)[:10_000] + rng.normal(0, 0.01, (10_000, 3))
        times = []
        for _ in range(runs):
            start = time.perf_counter()
            cross_validate(X, y, p, model="lwr", weights="gaussian", folds=20, seed=0)
            times.append(time.perf_counter() - start)
        out[f"{features}/10000"] = {"n": 10_000, "seconds": summary(times)}
    return out


SIM_TARGET_S = 10.0  # issue 14: a simulated scene of 14 objects on these 2 cores


def bench_sim(config, runs: int) -> dict:
    """`topgrasp sim`'s work on a scene of 14 objects (the clutter sample's 13 and a cube):
    the MuJoCo model built and every kept grasp tried (close, lift, shake), in this one
    process; median seconds of `runs`."""
    from topgrasp.io.scene_file import raw_scene
    from topgrasp.pipeline import Context, run_stages, stages_after
    from topgrasp.sim.results import attempts_of
    from topgrasp.sim.scene import Truth, simulate
    from topgrasp.synth import shapes as S
    from topgrasp.synth.render import BENCH_NOISE, Camera, render_scene
    from topgrasp.synth.scenes import clutter_objects, write_scene

    shapes = clutter_objects() + [S.box(0.05, 0.05, 0.08, name="cube").at(0.32, 0.19)]
    cloud, truth = render_scene(shapes, Camera.oblique(0.8, 40.0), BENCH_NOISE, 0, name="sim14")
    with tempfile.TemporaryDirectory() as tmp:
        ply = next(
            p for p in write_scene(Path(tmp), "sim14", cloud, truth, 0) if p.suffix == ".ply"
        )
        scene = run_stages(raw_scene(ply), ["load", *stages_after("load")], Context(config))
    objects = [(o.id, o.grasps) for o in scene.objects or ()]
    attempts = [a for *_, a in attempts_of(objects, config["grasp"].clearance)]
    times, held = [], 0
    for _ in range(runs):
        start = time.perf_counter()
        outcomes = simulate(Truth(truth), attempts, config.gripper, config.sim)
        times.append(time.perf_counter() - start)
        held = sum(o.held for _, o in outcomes)
    return {
        "n_objects": len(truth["objects"]),
        "n_grasps": len(attempts),
        "n_held": held,
        "seconds": summary(times),
    }


def side_by_side(ours: list[dict], pcl: list[dict]) -> list[dict]:
    """PAIRS rows: the median over runs of each side's summed stages (ms), then the total."""

    def med(runs, names):
        if not names:
            return None
        return round(
            statistics.median(sum(r["stages"].get(n, 0.0) for n in names) for r in runs), 3
        )

    known = {n for _, mine, _ in PAIRS for n in mine}
    extra = tuple((n, (n,), ()) for n in ours[0]["stages"] if n not in known)  # new stages
    rows = [
        {"stage": label, "ours": med(ours, mine), "pcl": med(pcl, theirs)}
        for label, mine, theirs in PAIRS + extra
    ]
    rows.append(
        {
            "stage": "total",
            "ours": summary([r["total"] for r in ours])["median"],
            "pcl": summary([r["total"] for r in pcl])["median"],
        }
    )
    return rows


def targets(doc: dict) -> list[dict]:
    """The targets: met is True/False, or None when this run could not check it."""
    out = []
    ours = doc["in_process"].get("default/clutter_s1")
    pcl = doc["pcl"].get("scenes", {}).get("clutter_s1")
    check = {
        "name": "default config in-process total on clutter_s1 <= PCL --voxel total (same run)",
        "unit": "ms",
    }
    if ours and pcl:
        value, limit = ours["total_ms"]["median"], pcl["total_ms"]["median"]
        check.update(value=value, limit=limit, met=value <= limit, ratio=round(value / limit, 3))
        plain = doc["in_process"].get("no-creases/clutter_s1")
        if plain:
            check["note"] = (
                f"without the crease search (cluster.crease_angle: null) "
                f"{plain['total_ms']['median']:.1f} ms, ratio "
                f"{plain['total_ms']['median'] / limit:.3f}"
            )
    else:
        check.update(
            value=ours and ours["total_ms"]["median"],
            limit=None,
            met=None,
            note="not checked: " + ("clutter_s1 missing" if not ours else "PCL anchor unavailable"),
        )
    out.append(check)
    help_s = doc["command"]["help"]["wall_s"]["median"]
    out.append(
        {
            "name": "topgrasp --help wall time",
            "unit": "s",
            "value": help_s,
            "limit": HELP_TARGET_S,
            "met": help_s < HELP_TARGET_S,
        }
    )
    rows = [
        (name, r)
        for name, g in doc.get("grasp_per_object", {}).items()
        for r in g.get("objects", ())
    ]
    check = {
        "name": f"grasp: candidate scoring per object median <= {GRASP_TARGET_MS:g} ms",
        "unit": "ms",
        "limit": GRASP_TARGET_MS,
    }
    if rows:
        # The median time to score one object, over the objects of both scenes; the
        # slowest object (bowls and mugs: thousands of rim candidates) is reported beside.
        name, worst = max(rows, key=lambda nr: nr[1]["ms"]["median"])
        value = round(statistics.median(r["ms"]["median"] for _, r in rows), 3)
        over = sum(r["ms"]["median"] > GRASP_TARGET_MS for _, r in rows)
        check.update(
            value=value,
            met=value <= GRASP_TARGET_MS,
            worst=f"{name}#{worst['id']}",
            over=over,
            n_objects=len(rows),
            note=f"value: the median over {len(rows)} objects of each one's median; "
            f"slowest {worst['ms']['median']:.3f} ms ({name} #{worst['id']}), "
            f"{over} over {GRASP_TARGET_MS:g} ms",
        )
    else:
        check.update(value=None, met=None, note="not checked: no scene with objects")
    out.append(check)
    for key, row in sorted(doc.get("learn", {}).items()):
        limit = LEARN_TARGETS_S[row["n"]]
        value = row["seconds"]["median"]
        out.append(
            {
                "name": f"learn: 20-fold CV of LWR, {key.split('/')[0]} features, "
                f"{row['n']} examples",
                "unit": "s",
                "value": round(value, 3),
                "limit": limit,
                "met": value < limit,
            }
        )
    sim = doc.get("sim")
    if sim:
        value = sim["seconds"]["median"]
        out.append(
            {
                "name": f"sim: every grasp of a {sim['n_objects']}-object scene tried in MuJoCo "
                f"({sim['n_grasps']} grasps, {sim['n_held']} held)",
                "unit": "s",
                "value": round(value, 3),
                "limit": SIM_TARGET_S,
                "met": value <= SIM_TARGET_S,
            }
        )
    return out


def print_tables(doc: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    # A pipe (make, CI logs) would get rich's 80 columns and wrapped tables.
    console = Console(width=None if sys.stdout.isatty() else 110)
    m = doc["machine"]
    console.print(
        f"[bold]topgrasp bench[/] {doc['date']}  commit {doc['commit'][:10]}"
        f"{' (dirty tree)' if doc['dirty'] else ''}  N={doc['runs']}  "
        f"load average {doc['loadavg_start'][0]} -> {doc['loadavg_end'][0]}"
    )
    console.print(
        f"{m['nproc']} x {m['cpu_model']}, python {m['python']}, "
        f"numpy {m['numpy']}, open3d {m['open3d']}"
    )

    runs = doc["in_process"]
    if runs:
        t = Table(
            title=f"In-process detect(), median of {doc['runs']} runs (ms)", title_justify="left"
        )
        t.add_column("stage")
        for key in runs:
            t.add_column(key, justify="right")
        names = list(dict.fromkeys(n for r in runs.values() for n in r["stages_ms"]))
        for n in names:
            t.add_row(
                n,
                *[
                    f"{r['stages_ms'][n]['median']:.1f}" if n in r["stages_ms"] else "-"
                    for r in runs.values()
                ],
            )
        t.add_row(
            "[bold]total[/]",
            *[f"[bold]{r['total_ms']['median']:.1f}[/]" for r in runs.values()],
            end_section=True,
        )
        t.add_row(
            "total min-max",
            *[f"{r['total_ms']['min']:.0f}-{r['total_ms']['max']:.0f}" for r in runs.values()],
        )
        t.add_row(
            "objects / grasps", *[f"{r['n_objects']} / {r['n_grasps']}" for r in runs.values()]
        )
        console.print(t)

    pcl = doc["pcl"]
    for name, p in pcl.get("scenes", {}).items():
        t = Table(
            title=f"{name}: ours vs PCL, median ms",
            title_justify="left",
            caption="ours: default config on .ply; PCL 1.13 C++ on .pcd --voxel; run alternately",
            caption_justify="left",
        )
        for head, just in (
            ("stage", "left"),
            ("ours", "right"),
            ("PCL", "right"),
            ("ours/PCL", "right"),
        ):
            t.add_column(head, justify=just)
        for row in p["side_by_side_ms"]:
            o, c = row["ours"], row["pcl"]
            ratio = f"{o / c:.2f}" if o is not None and c else "-"
            fmt = lambda v: "-" if v is None else f"{v:.1f}"
            bold = row["stage"] == "total"
            cells = [row["stage"], fmt(o), fmt(c), ratio]
            t.add_row(*[f"[bold]{x}[/]" if bold else x for x in cells])
        ours = runs[f"default/{name}"]
        t.add_row(
            "objects / grasps",
            f"{ours['n_objects']} / {ours['n_grasps']}",
            f"{p['n_clusters']} / {p['n_grasps']}",
            "",
        )
        console.print(t)
    if not pcl["available"]:
        console.print(f"PCL anchor: {pcl['reason']}")

    console.print(frame_rate.table(doc))
    grasps = {n: g for n, g in doc.get("grasp_per_object", {}).items() if g.get("objects")}
    if grasps:
        t = Table(
            title=f"Candidate scoring per object (grasp, 'antipodal'), median of "
            f"{doc['grasp_runs']} rounds (ms)",
            title_justify="left",
            caption="time of antipodal_grasps() for one object; `reachable` built once "
            "per scene, outside the clock (setup)",
            caption_justify="left",
        )
        for head in ("scene", "object", "points", "outline pts", "median", "min-max", "grasps"):
            t.add_column(head, justify="left" if head == "scene" else "right")
        for name, g in grasps.items():
            for i, r in enumerate(g["objects"]):
                slow = r["ms"]["median"] > GRASP_TARGET_MS
                med = f"{r['ms']['median']:.2f}"
                t.add_row(
                    name if i == 0 else "",
                    f"#{r['id']}",
                    str(r["n_points"]),
                    str(r["outline_vertices"]),
                    f"[red]{med}[/]" if slow else med,
                    f"{r['ms']['min']:.2f}-{r['ms']['max']:.2f}",
                    str(r["n_grasps"]) if r["status"] == "ok" else r["status"],
                    end_section=i == len(g["objects"]) - 1,
                )
        console.print(t)
        t = Table(
            title="grasp and quality stages, per scene (median ms)",
            title_justify="left",
            caption="per object: median over objects; setup: `reachable`",
            caption_justify="left",
        )
        for head in (
            "scene",
            "objects",
            "per object",
            "slowest",
            "setup",
            "grasp",
            "quality",
            "grasps",
            "quality/grasp",
        ):
            t.add_column(head, justify="left" if head == "scene" else "right")
        for name, g in grasps.items():
            qpg = g["quality_per_grasp_ms"]
            t.add_row(
                name,
                str(g["n_objects"]),
                f"{g['median_of_object_medians_ms']:.2f}",
                f"#{g['worst_object']}: {g['max_of_object_medians_ms']:.2f}",
                f"{g['setup_ms']['median']:.2f}",
                f"{g['grasp_stage_ms']['median']:.1f}",
                f"{g['quality_stage_ms']['median']:.1f}",
                str(g["n_grasps"]),
                "-" if qpg is None else f"{qpg['median']:.2f}",
            )
        console.print(t)

    t = Table(
        title="Whole command (subprocess, after one warm-up run)",
        title_justify="left",
        caption=f"peak RSS floor (the launcher alone): {doc['command_rss_floor_mib']} MiB",
        caption_justify="left",
    )
    for head in ("command", "runs", "wall s (median)", "min-max", "peak RSS MiB"):
        t.add_column(head, justify="left" if head == "command" else "right")
    for c in doc["command"].values():
        t.add_row(
            " ".join(["topgrasp"] + [Path(a).name if "/" in a else a for a in c["argv"][1:]]),
            str(c["runs"]),
            f"{c['wall_s']['median']:.3f}",
            f"{c['wall_s']['min']:.3f}-{c['wall_s']['max']:.3f}",
            f"{c['max_rss_mib']['median']:.0f}",
        )
    console.print(t)

    ev = doc.get("eval")
    if ev:
        t = Table(
            title=f"topgrasp eval over {Path(ev['dataset']).name} ({ev['n_scans']} scans), "
            f"median of {doc['eval_runs']} runs",
            title_justify="left",
            caption=f"the same scores in every run: {ev['same_scores']}",
            caption_justify="left",
        )
        for head in ("workers", "wall s (median)", "min-max", "scans/s"):
            t.add_column(head, justify="right")
        for w in EVAL_WORKERS:
            r = ev[f"workers/{w}"]
            t.add_row(
                str(w),
                f"{r['seconds']['median']:.2f}",
                f"{r['seconds']['min']:.2f}-{r['seconds']['max']:.2f}",
                f"{r['scans_per_s']:.2f}",
            )
        console.print(t)

    for tg in doc["targets"]:
        mark = {True: "[green]MET[/]", False: "[red]NOT MET[/]", None: "[yellow]NOT CHECKED[/]"}
        limit = "" if tg["limit"] is None else f" (limit {tg['limit']} {tg['unit']})"
        value = "-" if tg["value"] is None else f"{tg['value']} {tg['unit']}"
        extra = f", ratio {tg['ratio']}" if "ratio" in tg else ""
        console.print(
            f"target: {tg['name']}: {mark[tg['met']]} {value}{limit}{extra}"
            f"{'  ' + tg['note'] if 'note' in tg else ''}"
        )


if __name__ == "__main__":
    sys.exit(main())
