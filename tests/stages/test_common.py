"""One common suite over every registered stage (docs/architecture.md, "Tests").

For each stage in topgrasp.registry.STAGES: the default Config builds and validates; every
option is declared with `option(...)` and documented; a bad value gives the one standard
ConfigError; empty or degenerate input gives a status or an error naming the stage, never a
crash; the input scene is not mutated; the result is deterministic under the seed; what a
stage returns round-trips through its stage file.

The scenes are seed_world.ply run through the real pipeline up to the stage before.
A new stage must add its degenerate cases to DEGENERATE (a test checks that).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import replace
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from shapely.geometry import Polygon

from topgrasp.config import describe, from_mapping, resolve
from topgrasp.errors import ConfigError, InputError, StageError, TopgraspError
from topgrasp.io.clouds import write_cloud
from topgrasp.io.results import scene_document, schema
from topgrasp.io.scene_file import load_scene, raw_scene, save_scene
from topgrasp.model import Cloud, Scene
from topgrasp.options import build, fields_of
from topgrasp.pipeline import PIPELINE, Context, run_stages, stages_after
from topgrasp.registry import STAGES

ROOT = Path(__file__).resolve().parents[2]
SEED_WORLD = ROOT / "data" / "samples" / "seed_world.ply"
KINDS = {
    float: "float",
    int: "integer",
    bool: "boolean",
    str: "string",
    list: "4x4 rigid transform (four rows of four numbers)",
}


# ----------------------------------------------------------------------------- helpers


def fingerprint(value):
    """Everything in a value, arrays and polygons included, as comparable bytes."""
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__name__,) + tuple(
            (f.name, fingerprint(getattr(value, f.name))) for f in dataclasses.fields(value)
        )
    if isinstance(value, (tuple, list)):
        return tuple(fingerprint(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((k, fingerprint(v)) for k, v in value.items()))
    if hasattr(value, "wkb"):  # a shapely geometry
        return ("geometry", value.wkb)
    if isinstance(value, float) and math.isnan(value):
        return ("nan",)
    return value


def config_with(overrides: dict) -> PipelineConfig:  # noqa: F821
    return from_mapping(overrides)


def variants():
    """(stage, label, overrides): the defaults, then each bool flipped and each other choice."""
    for name, info in STAGES.items():
        yield name, "default", {}
        for key, default, base, _, c in fields_of(info.Config):
            if base is bool:
                yield name, f"{key}={not default}", {name: {key: not default}}
            for choice in c.choices or ():
                if choice != default:
                    yield name, f"{key}={choice}", {name: {key: choice}}


VARIANTS = {(name, label): overrides for name, label, overrides in variants()}


@pytest.fixture(scope="module")
def chain():
    """name -> the scene stage `name` gets in the pipeline; 'write' gets the finished scene.

    Tests compare fingerprints of them before and after a stage, so a stage that writes
    into its input is caught. (Read-only arrays would catch it sooner, but Open3D's
    Vector3dVector refuses read-only buffers even though it only copies them.)
    """
    # a gripper that opens wide enough for the 0.1 m cube, so every object gets grasps
    ctx = Context(resolve(None, ["gripper.max_opening=0.12"]))
    scene, before = raw_scene(SEED_WORLD), {}
    for name in PIPELINE:
        before[name] = scene
        scene = run_stages(scene, [name], ctx)
    before["write"] = scene
    assert scene.status == "ok" and all(obj.grasps for obj in scene.objects)
    return before


@pytest.fixture(scope="module")
def first_runs(chain, tmp_path_factory):
    """(stage, variant) -> (input fingerprint before, input fingerprint after, output), memoized
    so the mutation and determinism tests share one run of each slow stage."""
    folder = tmp_path_factory.mktemp("runs")
    memo = {}

    def get(name, label):
        if (name, label) not in memo:
            scene = chain[name]
            before = fingerprint(scene)
            out = run(name, scene, VARIANTS[name, label], folder / f"{name}-{label}-1.json")
            memo[name, label] = (before, fingerprint(scene), out)
        return memo[name, label]

    get.folder = folder
    return get


def run(name: str, scene: Scene, overrides: dict, output: Path):
    """Stage `name` alone on `scene`; for write, the bytes it wrote stand for its result."""
    cfg = config_with(overrides)
    out = STAGES[name].run(scene, cfg[name], Context(cfg, output))
    if name == "write":
        # what it wrote but its own time (wall time, the one thing two runs may not share)
        doc = json.loads(output.read_text())
        doc["timings"] = [t for t in doc["timings"] if t["stage"] != "write"]
        del doc["total_seconds"]
        report = output.with_suffix(".md")
        lines = report.read_text().splitlines() if report.exists() else None
        return (
            fingerprint(out),
            doc,
            lines and [line for line in lines if not line.startswith("- time: ")],
        )
    return fingerprint(out)


# ----------------------------------------------------------------------------- config


@pytest.mark.parametrize("name", list(STAGES))
def test_default_config_builds(name):
    Config = STAGES[name].Config
    cfg = Config()
    assert dataclasses.is_dataclass(cfg)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.x = 1
    assert resolve()[name] == cfg
    # The defaults pass their own constraints.
    assert build(Config, f"stage {name!r}", dataclasses.asdict(cfg)) == cfg


@pytest.mark.parametrize("name", list(STAGES))
def test_every_option_is_declared_and_documented(name):
    Config = STAGES[name].Config
    for f in dataclasses.fields(Config):
        assert "constraint" in f.metadata, f"{name}.{f.name} is not declared with option(...)"
        doc = f.metadata["constraint"].doc
        assert isinstance(doc, str) and doc.strip(), f"{name}.{f.name} has no doc"
        assert f.default is not dataclasses.MISSING, f"{name}.{f.name} has no default"
    assert [row[0] for row in describe(name)] == [f.name for f in dataclasses.fields(Config)]
    assert STAGES[name].summary.strip()


def bad_values():
    """(stage, option, bad value) for every option: wrong types, each bound crossed."""
    for name, info in STAGES.items():
        for key, _, base, optional, c in fields_of(info.Config):
            bad = []
            if base in (int, float):
                bad += ["abc", True]
                if c.low is not None:
                    bad.append(c.low if c.low_open else c.low - 1)
                if c.high is not None:
                    bad.append(c.high if c.high_open else c.high + 1)
                bad.append(1.5 if base is int else float("nan"))
            elif base is bool:
                bad += ["yes", 1]
            elif base is list:  # a 4x4 rigid transform
                scaled = [[2.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
                bad += [3, [[1, 0], [0, 1]], scaled]
            else:
                bad += [3, "not-a-choice"] if c.choices else [3]
            if not optional:
                bad.append(None)
            for value in bad:
                yield pytest.param(name, key, value, id=f"{name}.{key}={value!r}")


@pytest.mark.parametrize("name, key, value", list(bad_values()))
def test_bad_value_gives_the_standard_error(name, key, value):
    ((c, base, optional),) = [
        (c, base, opt) for k, _, base, opt, c in fields_of(STAGES[name].Config) if k == key
    ]
    expected = c.describe(KINDS[base]) + (" or null" if optional else "")
    with pytest.raises(ConfigError) as e:
        from_mapping({name: {key: value}})
    assert str(e.value) == f"stage '{name}': '{key}' must be {expected}; got {value!r}"
    assert e.value.exit_code == 2


def test_every_bounded_numeric_option_is_covered():
    covered = {(p.values[0], p.values[1]) for p in bad_values()}
    for name, info in STAGES.items():
        for key, _, base, _, c in fields_of(info.Config):
            if base in (int, float) and (c.low is not None or c.high is not None):
                assert (name, key) in covered


# ----------------------------------------------------------------------------- degenerate input


def _cloud(points) -> Cloud:
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return Cloud(points=points, index=np.arange(len(points), dtype=np.int64))


def _with_points(scene: Scene, points) -> Scene:
    """`scene` with its cloud replaced (table inliers emptied, objects dropped)."""
    table = None if scene.table is None else replace(scene.table, inliers=np.empty(0, np.int64))
    objects = None if scene.objects is None else ()
    return replace(scene, cloud=_cloud(points), table=table, objects=objects)


def _on_table(scene: Scene, n: int, height: float = 0.0, line: bool = False) -> np.ndarray:
    """(n, 3) points `height` above the table's origin: one point repeated, or on a line."""
    frame = scene.table.frame
    steps = np.linspace(-0.1, 0.1, n) if line else np.zeros(n)
    return frame[:3, 3] + np.outer(steps, frame[:3, 0]) + height * frame[:3, 2]


def _shape(kind: str, n: int = 500) -> np.ndarray:
    """Degenerate clouds 0.8 m in front of the sensor, in its working range."""
    base = np.array([0.0, 0.0, 0.8])
    if kind == "empty":
        return np.empty((0, 3))
    if kind == "one":
        return base[None]
    if kind == "coincident":
        return np.tile(base, (n, 1))
    if kind == "collinear":
        return base + np.outer(np.linspace(-0.2, 0.2, n), [1.0, 0.0, 0.0])
    raise ValueError(kind)


def _objects_of(scene: Scene, rows: int) -> Scene:
    """Every object cut to its first `rows` points."""
    return replace(scene, objects=tuple(replace(o, index=o.index[:rows]) for o in scene.objects))


def _moved_object(scene: Scene, line: bool) -> Scene:
    """Object 0's points moved onto one point (or a line) 5 cm above the table."""
    obj = scene.objects[0]
    points = scene.cloud.points.copy()
    points[obj.index] = _on_table(scene, len(obj.index), 0.05, line)
    return replace(scene, cloud=replace(scene.cloud, points=points))


def _tops(scene: Scene, points2d) -> Scene:
    """Every top surface with its 2-D points replaced by `points2d(old)`."""
    return replace(
        scene,
        objects=tuple(
            o
            if o.top is None
            else replace(o, top=replace(o.top, points2d=points2d(o.top.points2d)))
            for o in scene.objects
        ),
    )


def _outlines(scene: Scene, polygon) -> Scene:
    return replace(
        scene,
        objects=tuple(
            o if o.top is None else replace(o, top=replace(o.top, outline=polygon))
            for o in scene.objects
        ),
    )


def _grasps(scene: Scene, change) -> Scene:
    return replace(
        scene,
        objects=tuple(replace(o, grasps=tuple(change(g) for g in o.grasps)) for o in scene.objects),
    )


def _write_file(folder: Path, name: str, points) -> Path:
    path = folder / name
    write_cloud(path, _cloud(points))
    return path


def _write_text(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


# -- what must come out


def status_starts(prefix: str):
    def check(out, name, scene):
        assert isinstance(out, Scene), out
        assert out.status.startswith(prefix + ": "), out.status

    return check


def ok_or_status(prefix: str):
    """A scene whose status is ok, or `prefix: reason`."""

    def check(out, name, scene):
        assert isinstance(out, Scene), out
        assert out.status == "ok" or out.status.startswith(prefix + ": "), out.status
        assert len(out.cloud) <= len(scene.cloud)

    return check


def no_objects(out, name, scene):
    status_starts("no_objects")(out, name, scene)
    assert out.objects == ()


def objects_status(prefix: str, only_first: bool = False):
    """The degenerate objects get `prefix: reason` and no result; the scene itself goes on."""

    def check(out, name, scene):
        assert isinstance(out, Scene), out
        assert out.status == "ok"
        assert len(out.objects) == len(scene.objects)
        for i, obj in enumerate(out.objects):
            if only_first and i > 0:
                assert obj.status == "ok"
                continue
            assert obj.status.startswith(prefix + ": "), obj.status
            assert not obj.grasps
            if prefix == "no_top_surface":
                assert obj.top is None
            if prefix == "no_outline":
                assert obj.top.outline is None

    return check


def finite_grasps_or_no_grasp(out, name, scene):
    """Each object has finite grasps, or status 'no_grasp: reason' and none."""
    assert isinstance(out, Scene), out
    for obj in out.objects:
        if obj.status == "ok":
            assert obj.grasps, obj
        else:
            assert obj.status.startswith("no_grasp: ") and not obj.grasps, obj.status
        for g in obj.grasps:
            for a in (g.contacts, g.normals, g.center, g.approach, g.closing, g.pose):
                assert np.isfinite(a).all()
            assert g.width >= 0
            assert all(math.isfinite(v) for v in g.metrics.values())


def finite_metrics(out, name, scene):
    assert isinstance(out, Scene), out
    for obj in out.objects:
        for g in obj.grasps:
            assert g.metrics and all(math.isfinite(v) for v in g.metrics.values()), g.metrics


def input_error_naming(fragment: str):
    def check(out, name, scene):
        assert isinstance(out, InputError), out
        assert str(out).startswith(str(scene.source.path)) and fragment in str(out)
        assert "\n" not in str(out)

    return check


def unchanged_grasps(out, name, scene):
    assert isinstance(out, Scene), out
    assert all(g.learned is None for obj in out.objects for g in obj.grasps)


def model_error(fragment: str):
    def check(out, name, scene):
        assert isinstance(out, InputError) and fragment in str(out), out
        assert "\n" not in str(out)

    return check


def stage_error(out, name, scene):
    assert isinstance(out, StageError), out
    assert str(out).startswith(f"stage '{name}': ")


def valid_document(out, name, scene):
    assert isinstance(out, Scene), out
    doc = json.loads(Path(out.source.path + ".grasps.json").read_text())
    jsonschema.validate(doc, schema())
    assert doc["status"] == scene.status


# -- the cases: stage -> label -> (build(chain, folder) -> (scene, overrides, output), check)


def _cloud_cases(check, overrides=None):
    return {
        kind: (
            lambda c, d, name, kind=kind: (
                _with_points(c[name], _shape(kind)),
                overrides or {},
                None,
            ),
            check,
        )
        for kind in ("empty", "one", "coincident", "collinear")
    }


def _load_case(filename, points):
    def build(c, d, name):
        if points is None:
            (d / filename).write_bytes(b"")
        else:
            _write_file(d, filename, points)
        return raw_scene(d / filename), {}, None

    return build


def _hull_cases():
    cases = {}
    for backend in ("pcl", "alphashape", "concave", "convex"):
        for label, points2d in [
            ("0pts", lambda p: p[:0]),
            ("1pt", lambda p: p[:1]),
            ("2pts", lambda p: p[:2]),
            ("collinear", lambda p: np.c_[p[:, 0], np.zeros(len(p))]),
            ("coincident", lambda p: np.repeat(p[:1], len(p), axis=0)),
        ]:
            cases[f"{label}-{backend}"] = (
                lambda c, d, name, f=points2d, b=backend: (
                    _tops(c[name], f),
                    {"hull": {"backend": b}},
                    None,
                ),
                objects_status("no_outline"),
            )
    return cases


def _grasp_cases():
    cases = {}
    outlines = {
        "empty": Polygon(),
        "far_away": Polygon([(10, 10), (10.1, 10), (10, 10.1)]),
        "sliver": Polygon([(-0.05, 0), (0.05, 0), (0.05, 1e-12), (-0.05, 1e-12)]),
        "speck": Polygon([(0, 0), (1e-9, 0), (0, 1e-9)]),
        "ring": Polygon(
            [(-1, -1), (1, -1), (1, 1), (-1, 1)],
            [[(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]],
        ),
    }
    for label, polygon in outlines.items():
        for center in ("centroid", "auto"):
            for opposite in ("ray", "nearest_vertex"):
                cases[f"{label}-seed-{center}-{opposite}"] = (
                    lambda c, d, name, p=polygon, ce=center, op=opposite: (
                        _outlines(c[name], p),
                        {"grasp": {"method": "seed", "center": ce, "opposite": op}},
                        None,
                    ),
                    objects_status("no_grasp")
                    if label in ("empty", "far_away") and center == "centroid" or label == "empty"
                    else finite_grasps_or_no_grasp,
                )
        cases[f"{label}-antipodal"] = (
            lambda c, d, name, p=polygon: (_outlines(c[name], p), {}, None),
            objects_status("no_grasp") if label == "empty" else finite_grasps_or_no_grasp,
        )
    return cases


def _write_case(c, d, name):
    # A scene that stopped at crop (nothing in range) still gets its document.
    scene = run_stages(
        raw_scene(_write_file(d, "far.ply", _shape("collinear") + [0, 0, 5])),
        ["load", "crop"],
        Context(resolve()),
    )
    return scene, {}, Path(str(scene.source.path) + ".grasps.json")


DEGENERATE = {
    "load": {
        "empty_file": (_load_case("empty.ply", None), input_error_naming("empty file")),
        "all_nan": (
            _load_case("nan.ply", np.full((50, 3), np.nan)),
            input_error_naming("no finite points"),
        ),
    },
    "crop": {
        "empty": (
            lambda c, d, name: (_with_points(c[name], _shape("empty")), {}, None),
            status_starts("no_points"),
        ),
        "all_nan": (
            lambda c, d, name: (_with_points(c[name], np.full((50, 3), np.nan)), {}, None),
            status_starts("no_points"),
        ),
        "out_of_range": (
            lambda c, d, name: (_with_points(c[name], _shape("collinear") + 5), {}, None),
            status_starts("no_points"),
        ),
        "one_point": (
            lambda c, d, name: (_with_points(c[name], _shape("one")), {}, None),
            ok_or_status("no_points"),
        ),
    },
    "denoise": _cloud_cases(
        ok_or_status("no_points"), {"denoise": {"enabled": True, "neighbors": 5}}
    ),
    "downsample": _cloud_cases(ok_or_status("no_points")),
    "table": _cloud_cases(status_starts("no_table")),
    "cluster": {
        **{
            kind: (
                lambda c, d, name, kind=kind: (
                    _with_points(
                        c[name],
                        _on_table(
                            c[name],
                            0 if kind == "empty" else 1 if kind == "one" else 500,
                            line=kind == "collinear",
                        ),
                    ),
                    {},
                    None,
                ),
                no_objects,
            )
            for kind in ("empty", "one", "coincident", "collinear")
        },
        "min_points_1": (
            lambda c, d, name: (
                _with_points(c[name], _on_table(c[name], 3, 0.05, line=True)),
                {"cluster": {"min_points": 1}},
                None,
            ),
            ok_or_status("no_objects"),
        ),
    },
    "top_surface": {
        "1pt_objects": (
            lambda c, d, name: (_objects_of(c[name], 1), {}, None),
            objects_status("no_top_surface"),
        ),
        "3pt_objects": (
            lambda c, d, name: (_objects_of(c[name], 3), {"top_surface": {"min_points": 3}}, None),
            objects_status("no_top_surface"),
        ),
        "coincident_object": (
            lambda c, d, name: (_moved_object(c[name], False), {}, None),
            objects_status("no_top_surface", only_first=True),
        ),
        "collinear_object": (
            lambda c, d, name: (_moved_object(c[name], True), {}, None),
            objects_status("no_top_surface", only_first=True),
        ),
    },
    "hull": _hull_cases(),
    "grasp": _grasp_cases(),
    "quality": {
        "coincident_contacts": (
            lambda c, d, name: (
                _grasps(
                    c[name], lambda g: replace(g, contacts2d=np.repeat(g.contacts2d[:1], 2, axis=0))
                ),
                {},
                None,
            ),
            finite_metrics,
        ),
        "zero_normals": (
            lambda c, d, name: (
                _grasps(c[name], lambda g: replace(g, normals2d=np.zeros((2, 2)))),
                {},
                None,
            ),
            finite_metrics,
        ),
        "polygon_com": (
            lambda c, d, name: (c[name], {"quality": {"centre_of_mass": "polygon"}}, None),
            finite_metrics,
        ),
    },
    "orientation": {
        "no_model": (lambda c, d, name: (c[name], {}, None), unchanged_grasps),
        "missing_model": (
            lambda c, d, name: (c[name], {"orientation": {"model": str(d / "none.json")}}, None),
            model_error("no such model file"),
        ),
        "not_a_model": (
            lambda c, d, name: (
                c[name],
                {"orientation": {"model": str(_write_text(d, "other.json", "{}"))}},
                None,
            ),
            model_error("not a topgrasp orientation model"),
        ),
    },
    "write": {
        "no_output": (lambda c, d, name: (c[name], {}, None), stage_error),
        "no_points_scene": (_write_case, valid_document),
    },
}


def test_every_stage_has_degenerate_cases():
    assert set(DEGENERATE) == set(STAGES)
    assert all(DEGENERATE.values())


@pytest.mark.parametrize(
    "name, label", [(n, label) for n, cases in DEGENERATE.items() for label in cases]
)
def test_degenerate_input_gives_status_or_error_never_a_crash(chain, tmp_path, name, label):
    build_case, check = DEGENERATE[name][label]
    scene, overrides, output = build_case(chain, tmp_path, name)
    before = fingerprint(scene)
    cfg = config_with(overrides)
    try:
        out = STAGES[name].run(scene, cfg[name], Context(cfg, output))
    except TopgraspError as e:  # allowed: a clear error; anything else is a crash
        out = e
    check(out, name, scene)
    assert fingerprint(scene) == before


# ----------------------------------------------------------------------------- contract


@pytest.mark.parametrize("name, label", list(VARIANTS))
def test_input_scene_not_mutated(first_runs, name, label):
    before, after, _ = first_runs(name, label)
    assert after == before


@pytest.mark.parametrize("name, label", list(VARIANTS))
def test_deterministic_under_the_seed(chain, first_runs, name, label):
    _, _, first = first_runs(name, label)
    again = run(
        name, chain[name], VARIANTS[name, label], first_runs.folder / f"{name}-{label}-2.json"
    )
    assert again == first


@pytest.mark.parametrize("name", list(PIPELINE))
def test_stage_returns_a_new_scene_with_its_result(chain, name):
    after = chain[(stages_after(name) + ("write",))[0]]  # the scene the next stage is given
    assert after is not chain[name]
    assert after.stages_run == chain[name].stages_run + (name,)
    have = frozenset().union(*(STAGES[s].provides for s in after.stages_run))
    assert STAGES[name].provides <= have


@pytest.mark.parametrize("name", list(PIPELINE))
def test_result_round_trips_through_its_stage_file(chain, tmp_path, name):
    after = chain[(stages_after(name) + ("write",))[0]]  # the scene the next stage is given
    config = resolve().as_dict()
    path = tmp_path / f"{name}.ply"
    save_scene(path, after, config)
    loaded = load_scene(path)
    assert scene_document(loaded, config) == scene_document(after, config)
    # Rebuilt with the stages' own functions: bit for bit the same scene, but for the points
    # the crop dropped, which stage files do not carry (the cluster stage's warning about
    # objects the crop cut off needs them: `detect` gives it, a cluster stage file run alone
    # cannot) and which the cluster stage lets go.
    assert loaded.beyond is None and (after.beyond is None) == (
        name not in stages_after("load", before="cluster")
    )
    assert fingerprint(loaded) == fingerprint(dataclasses.replace(after, beyond=None))


def test_write_output_validates(chain, tmp_path):
    cfg = resolve()
    out = tmp_path / "grasps.json"
    STAGES["write"].run(chain["write"], cfg["write"], Context(cfg, out))
    doc = json.loads(out.read_text())
    jsonschema.validate(doc, schema())
    assert doc["timings"][-1]["stage"] == "write"  # its own time: building the document
    expected = json.loads(json.dumps(scene_document(chain["write"], cfg.as_dict())))
    assert {**doc, "timings": doc["timings"][:-1], "total_seconds": None} == {
        **expected,
        "total_seconds": None,
    }
