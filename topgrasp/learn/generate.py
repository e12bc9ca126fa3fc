"""A labelled-grasp set rendered in the paper's setting, in the format of
`topgrasp.learn.labels` (the shipped one is ``data/samples/grasp_labels``,
``generate(folder, seed=0)``).

The paper's setting, and the label rule
---------------------------------------

The paper (Sec. III-C) trains on about 80 grasps on cups, plates and blocks at 0.2 to 0.6 m
from the base of a Katana arm, whose wrist rolls fully and whose approach lies in the vertical
plane through the base and the grasp point: "Beyond a certain fundamental distance of about
0.35 m, it is impossible for the arm to perform a vertical grasp. Conversely, within 0.35 m,
the arm cannot perform horizontal grasps." World frame: z up, table top z = 0, the robot base
at the world origin on the table; the objects stand in front of it (+y), the depth camera
looks down on them obliquely from behind and to the right of the base (`CAMERA_POSITION`).
Each object gets one grasp point, on its rim or top edge, and the label of the best grasp
there that the arm can make.

Notation: p the grasp point, d = |p - base| (3-D, the paper's ||p||), u the horizontal unit
vector from the base towards p, s = z x u (horizontal, across the reach). Each grasp point
has a pinch normal n, the direction across the thin part of the object the fingers close on:

- cup (a mug, a handle-less cup, or a solid cylinder), grasp point on the rim (the top of the
  wall; the top edge of a solid cylinder): n = the wall's outward horizontal normal r;
- block (a box), grasp point on a top edge: n = the outward normal m of that side face;
- plate (a flat disc or a thin box), grasp point on the top edge: n = z (across the plate's
  thickness); its horizontal alternative is the edge's outward normal e.

Label (exact, before noise):

- d < 0.35 m, vertical grasp (approach straight down, so the closing direction must be
  horizontal): label = the horizontal part of n, normalised; for a plate (n vertical) the
  edge normal e, a top-down pinch of the plate's edge (a flat plate offers no true antipodal
  pair from above: e is the horizontal direction its edge offers). Cups and blocks: r
  (across the rim wall, across the solid cylinder) or m (across the block). The grasp point
  is any visible rim / top-edge point (not on a mug's handle side).
- d >= 0.35 m, horizontal grasp (approach along u, so the closing direction must be
  perpendicular to u): label = n - (n . u) u, normalised. Cups: +-s, at a rim point on the
  cup's flank as seen from the base (r within 30 deg of +-s); blocks: +-s, on a face whose
  normal is the nearest of the four to +-s (within 45 deg); plates: z, a vertical pinch of
  the edge facing the base (e within 45 deg of -u).

So within reach the label is the local surface geometry's own horizontal normal, beyond it
that normal projected onto the plane across the reach (equal to it where the point is
chosen on the flank, up to 30 / 45 deg off on blocks), and a plate's label flips from
horizontal to vertical at the boundary. Grasp points are placed 2 cm or more from the
boundary (d in [0.21, 0.33] or [0.37, 0.59]) so that each side is unambiguous, half of them on
each side, one third of the objects of each kind.

Human-like noise: each label is turned by an angle drawn from a half-normal distribution
(sigma 6 deg) clipped to [1, 15] deg, about a uniformly random axis perpendicular to it, and
its sign is random (labels are sign-free). The noiseless label, the angle and the grasp's
approach direction are kept in each grasp's ``synthetic`` field.

The clouds are real renders (`topgrasp.synth.render_scene`, 448 x 252 pixels, 66 deg
horizontal field of view, the bench sensor's depth noise: 1.5 mm at 1 m, 0.5 % dropout),
cropped to the objects and the table within 1.5 cm of them, with float coordinates, the
per-point ``label`` (1 table, 20 + 10 k object k, the object named ``<sub-kind>_k``: mug,
cup, cylinder, block, plate, tray) and the
pixel ``index`` (the organized grid is kept), no colours: ten scenes of eight objects take
2.3 MB. Each grasp point is a rendered point of its object (the one nearest the analytic rim /
edge point, at most 4 mm from it). Same seed, same bytes.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from topgrasp.errors import ConfigError
from topgrasp.learn.labels import LABELS_FILE, SCHEMA, VERSION

#: The paper's reach boundary: vertical grasps within it, horizontal ones beyond (metres).
REACH_BOUNDARY = 0.35
#: The arm's base: the world origin, on the table top.
ROBOT_BASE = (0.0, 0.0, 0.0)
#: The depth camera: behind and to the right of the base, looking down on the workspace.
CAMERA_POSITION = (0.25, -0.35, 0.80)
CAMERA_TARGET = (0.04, 0.35, 0.0)
CAMERA_HFOV_DEG = 66.0
RESOLUTION = (448, 252)

#: Grasp-point distances from the base, per grasp type (2 cm clear of the boundary).
VERTICAL_BAND = (0.21, 0.33)
HORIZONTAL_BAND = (0.37, 0.59)
#: Objects stand within this angle of the base's forward direction (+y), degrees.
MAX_AZIMUTH_DEG = 60.0
GAP = 0.025  # between footprints, metres
SNAP = 0.004  # a grasp point is a rendered point at most this far from the analytic one
TABLE_MARGIN = 0.015  # table points kept around the objects, metres
NOISE_SIGMA_DEG, NOISE_MIN_DEG, NOISE_MAX_DEG = 6.0, 1.0, 15.0
OBJECTS_PER_SCENE = 8
OBJECT_KINDS = ("cup", "block", "plate")

_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class _Candidate:
    """A possible grasp point on an object (world frame) with its geometry."""

    point: np.ndarray  # (3,) analytic point on the rim / top edge
    normal: np.ndarray  # (3,) pinch normal n
    edge: np.ndarray  # (3,) horizontal outward normal there (r, m or e)


@dataclass(frozen=True)
class Generated:
    """What `generate` wrote, and the truth behind it.

    labels_json, clouds : the files written
    labels, exact_labels : (m, 3) unit, the written (noisy, random sign) and the noiseless
        labels, in the clouds' frames, in file order
    noise_deg : (m,) angle between the two (sign-free), degrees
    vertical : (m,) bool, True for a vertical (top-down) grasp, False for a horizontal one
    distances : (m,) distance of each grasp point from the robot base, metres
    kinds : (m,) "cup", "plate" or "block"
    """

    labels_json: Path
    clouds: tuple[Path, ...]
    labels: np.ndarray
    exact_labels: np.ndarray
    noise_deg: np.ndarray
    vertical: np.ndarray
    distances: np.ndarray
    kinds: tuple[str, ...]


def camera(resolution: tuple[int, int] = RESOLUTION):
    """The generated set's depth camera (`topgrasp.synth.Camera`)."""
    from topgrasp.synth.render import Camera

    return Camera.from_fov(
        CAMERA_POSITION,
        CAMERA_TARGET,
        width=resolution[0],
        height=resolution[1],
        hfov_deg=CAMERA_HFOV_DEG,
    )


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _make_shape(kind: str, rng: np.random.Generator, k: int):
    """A random object of `kind` (object frame, not yet placed)."""
    from topgrasp.synth import shapes as S

    u = rng.uniform
    if kind == "cup":
        sub = ("mug", "cup", "cylinder")[int(rng.integers(3))]
        if sub == "mug":
            return S.mug(
                u(0.032, 0.042), u(0.08, 0.11), u(0.004, 0.006), u(0.025, 0.03), name=f"mug_{k}"
            )
        if sub == "cup":
            return S.mug(
                u(0.03, 0.04),
                u(0.07, 0.10),
                u(0.004, 0.006),
                0.0,
                name=f"cup_{k}",
                color=(220, 220, 210),
            )
        return S.cylinder(u(0.025, 0.038), u(0.06, 0.12), name=f"cylinder_{k}")
    if kind == "block":
        return S.box(u(0.04, 0.075), u(0.04, 0.075), u(0.03, 0.08), name=f"block_{k}")
    if rng.random() < 0.5:
        return S.cylinder(u(0.075, 0.10), u(0.012, 0.018), name=f"plate_{k}", color=(235, 235, 225))
    return S.box(
        u(0.14, 0.20), u(0.10, 0.14), u(0.010, 0.016), name=f"tray_{k}", color=(120, 170, 200)
    )


def _candidates(shape, kind: str) -> list[_Candidate]:
    """Grasp-point candidates on the rim / top edges of a placed shape, world frame."""
    c, s = math.cos(shape.yaw), math.sin(shape.yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    origin = np.array([shape.x, shape.y, 0.0])
    h = shape.top_height
    local: list[tuple[np.ndarray, np.ndarray]] = []  # (point, outward horizontal normal)
    if shape.type in ("mug", "cylinder"):
        p = shape.params
        rho = p["radius"] - p["wall"] / 2.0 if shape.type == "mug" else p["radius"]
        for a in np.radians(np.arange(0.0, 360.0, 5.0)):
            if shape.type == "mug" and p["handle"] > 0 and min(a, 2 * np.pi - a) < np.radians(50):
                continue  # the handle's side
            r = np.array([math.cos(a), math.sin(a), 0.0])
            local.append((rho * r + [0.0, 0.0, h], r))
    else:  # box: the top edges of the four side faces, over their middle 60 %
        hx, hy = shape.params["sx"] / 2.0, shape.params["sy"] / 2.0
        for t in np.linspace(-0.6, 0.6, 7):
            for m, pt in (
                ((1, 0), (hx, t * hy)),
                ((-1, 0), (-hx, t * hy)),
                ((0, 1), (t * hx, hy)),
                ((0, -1), (t * hx, -hy)),
            ):
                local.append((np.array([pt[0], pt[1], h]), np.array([m[0], m[1], 0.0])))
    out = []
    for pt, e in local:
        e_w = rot @ e
        n = _Z.copy() if kind == "plate" else e_w
        out.append(_Candidate(rot @ pt + origin, n, e_w))
    return out


def exact_label(
    point: np.ndarray, normal: np.ndarray, edge: np.ndarray, base=ROBOT_BASE
) -> tuple[np.ndarray, np.ndarray, bool]:
    """The label rule (module docstring), world frame (z up).

    point (3,) the grasp point, normal (3,) its pinch normal n, edge (3,) the horizontal
    outward normal there, base (3,) the robot base.
    returns (label (3,) unit, approach (3,) unit, vertical: True for a top-down grasp)
    """
    point, normal, edge, base = (np.asarray(v, float) for v in (point, normal, edge, base))
    d = float(np.linalg.norm(point - base))
    u = _unit(np.array([point[0] - base[0], point[1] - base[1], 0.0]))
    if d < REACH_BOUNDARY:
        h = normal - (normal @ _Z) * _Z
        label = _unit(h) if np.linalg.norm(h) > 1e-6 else _unit(edge - (edge @ _Z) * _Z)
        return label, -_Z, True
    return _unit(normal - (normal @ u) * u), u, False


def _eligible(kind: str, cand: _Candidate, vertical: bool, base: np.ndarray) -> bool:
    """Whether a candidate gives a sound grasp of the wanted type (module docstring)."""
    d = float(np.linalg.norm(cand.point - base))
    lo, hi = VERTICAL_BAND if vertical else HORIZONTAL_BAND
    if not lo <= d <= hi:
        return False
    if vertical:
        return True
    u = _unit(np.array([cand.point[0] - base[0], cand.point[1] - base[1], 0.0]))
    s = np.cross(_Z, u)
    if kind == "cup":
        return abs(cand.edge @ s) >= math.cos(math.radians(30))
    if kind == "plate":
        return -(cand.edge @ u) >= math.cos(math.radians(45))
    # block: a face whose normal is the nearest of the four to +-s
    return abs(cand.edge @ s) >= math.cos(math.radians(45))


def _place(
    shape, kind: str, vertical: bool, placed: list, rng: np.random.Generator, base: np.ndarray
):
    """Place `shape` so that it has eligible grasp points in its band and clears the others.
    Returns (placed shape, eligible candidates in random order), or None."""
    from shapely import Point

    band = VERTICAL_BAND if vertical else HORIZONTAL_BAND
    reach = Point(base[0], base[1]).buffer(0.12)
    for _ in range(400):
        az = math.radians(rng.uniform(-MAX_AZIMUTH_DEG, MAX_AZIMUTH_DEG))
        rho = rng.uniform(band[0] - 0.05, band[1] + 0.05)
        s = shape.at(
            base[0] + rho * math.sin(az),
            base[1] + rho * math.cos(az),
            rng.uniform(0.0, 2.0 * math.pi),
        )
        fp = s.footprint()
        if fp.distance(reach) < GAP or any(fp.distance(o) < GAP for o, _ in placed):
            continue
        cands = [c for c in _candidates(s, kind) if _eligible(kind, c, vertical, base)]
        if len(cands) >= 2:
            order = rng.permutation(len(cands))
            return s, [cands[i] for i in order]
    return None


def _noisy(label: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """The label turned by a human-like error (module docstring), random sign."""
    angle = float(np.clip(abs(rng.normal(0.0, NOISE_SIGMA_DEG)), NOISE_MIN_DEG, NOISE_MAX_DEG))
    a = rng.standard_normal(3)
    a = _unit(a - (a @ label) * label)
    t = math.radians(angle)
    v = math.cos(t) * label + math.sin(t) * a
    return (v if rng.random() < 0.5 else -v), angle


def generated_files(
    folder: str | Path, n_grasps: int, objects_per_scene: int = OBJECTS_PER_SCENE
) -> list[Path]:
    """The files `generate` writes into `folder`: each scene's cloud, then labels.json."""
    n_scenes = len(_scene_sizes(n_grasps, objects_per_scene))
    return [Path(folder) / f"{scene_name(i)}.ply" for i in range(n_scenes)] + [
        Path(folder) / LABELS_FILE
    ]


def scene_name(index: int) -> str:
    return f"scene_{index:02d}"


def _scene_sizes(n_grasps: int, per_scene: int) -> list[int]:
    """How many grasps (objects) each scene gets; ConfigError for fewer than one grasp."""
    if n_grasps < 1:
        raise ConfigError(naming=lambda n: f"{n('n_grasps')} {n_grasps}: at least 1")
    n_scenes = max(1, round(n_grasps / per_scene))
    return [n_grasps // n_scenes + (i < n_grasps % n_scenes) for i in range(n_scenes)]


def _dump(doc: dict) -> str:
    """JSON, one field per line but each list of numbers on one line."""
    text = json.dumps(doc, indent=1, ensure_ascii=True)
    return (
        re.sub(
            r"\[\s+([-+0-9.eE]+(?:,\s+[-+0-9.eE]+)*)\s+\]",
            lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]",
            text,
        )
        + "\n"
    )


def _r(v, digits: int = 9) -> list[float]:
    return [round(float(c), digits) + 0.0 for c in v]  # + 0.0: no "-0.0"


def generate(
    folder: str | Path,
    n_grasps: int = 80,
    seed: int = 0,
    *,
    objects_per_scene: int = OBJECTS_PER_SCENE,
    resolution: tuple[int, int] = RESOLUTION,
) -> Generated:
    """Render a labelled-grasp set in the paper's setting into `folder` (created if needed).

    n_grasps grasps, one per object, on round(n_grasps / objects_per_scene) scenes; cups,
    blocks and plates in turn, half of the grasp points within the 0.35 m reach boundary
    (vertical grasps) and half beyond it (horizontal grasps); labels by the rule of the
    module docstring, with human-like noise. Writes `scene_XX.ply` per scene and
    labels.json, all replaced together (io/atomic.py's output_set) once every scene is made;
    existing other files in `folder` are left alone. The same arguments give byte-identical
    files. Returns a `Generated` with the noiseless labels.
    """
    from topgrasp.io.atomic import atomic_output, new_folder, output_set
    from topgrasp.io.clouds import write_cloud
    from topgrasp.model import Cloud
    from topgrasp.synth import shapes as S
    from topgrasp.synth.render import Noise, Room, object_label, render_scene

    out = Path(folder)
    rng = np.random.default_rng(seed)
    cam = camera(resolution)
    rot = cam.rotation  # camera -> world
    base = np.asarray(ROBOT_BASE, float)
    room = Room(table=S.table(1.4, 1.4))
    noise = Noise()  # the bench sensor: 1.5 mm at 1 m, 0.5 % dropout

    scenes_doc, clouds = [], []  # clouds: (path, Cloud, comments), written at the end
    rec: dict[str, list] = {k: [] for k in ("label", "exact", "angle", "vertical", "dist", "kind")}
    g = 0  # global object counter: kind = OBJECT_KINDS[g % 3], vertical = (g // 3) % 2 == 0
    for si, n_obj in enumerate(_scene_sizes(n_grasps, objects_per_scene)):
        specs = []
        for k in range(n_obj):
            kind, vertical = OBJECT_KINDS[(g + k) % 3], ((g + k) // 3) % 2 == 0
            specs.append((kind, vertical, _make_shape(kind, rng, k)))
        g += n_obj
        # Big ones first: plates need the room.
        order = sorted(range(n_obj), key=lambda k: -specs[k][2].footprint().area)
        placed: dict[int, tuple] = {}
        for _attempt in range(30):
            for k in order:
                if k in placed:
                    continue
                kind, vertical, shape = specs[k]
                others = [(v[0].footprint(), None) for v in placed.values()]
                got = _place(shape, kind, vertical, others, rng, base)
                if got is None:
                    raise RuntimeError(f"generate: cannot place object {k} of scene {si}")
                placed[k] = got
            objs = [placed[k][0] for k in range(n_obj)]
            render_seed = int(rng.integers(2**31))
            cloud, _ = render_scene(objs, cam, noise, render_seed, room=room, name=scene_name(si))
            pts32 = cloud.points.astype(np.float32).astype(np.float64)  # as written
            world = cam.to_world(pts32)
            chosen: dict[int, tuple] = {}
            for k in range(n_obj):
                own = np.flatnonzero(cloud.labels == object_label(k))
                if not len(own):
                    continue
                tree = cKDTree(world[own])
                for cand in placed[k][1]:
                    dist, j = tree.query(cand.point)
                    if dist <= SNAP:
                        chosen[k] = (cand, int(own[j]))
                        break
            missing = [k for k in range(n_obj) if k not in chosen]
            if not missing:
                break
            for k in missing:  # not visible: place it elsewhere and render again
                del placed[k]
        else:
            raise RuntimeError(f"generate: scene {si}: grasp points stay hidden")

        # Crop: the objects, and the table within TABLE_MARGIN of them.
        labels_px = cloud.labels
        is_obj = labels_px >= object_label(0)
        table = np.flatnonzero(labels_px == 1)
        near, _ = cKDTree(world[is_obj][:, :2]).query(
            world[table][:, :2], distance_upper_bound=TABLE_MARGIN
        )
        keep = np.zeros(len(labels_px), bool)
        keep[is_obj] = True
        keep[table[np.isfinite(near)]] = True
        kept = cloud.take(np.flatnonzero(keep))
        name = scene_name(si)
        ply = out / f"{name}.ply"
        clouds.append(
            (
                ply,
                Cloud(
                    points=kept.points,
                    index=kept.index,
                    colors=None,
                    labels=kept.labels,
                    width=cloud.width,
                    height=cloud.height,
                ),
                (
                    f"topgrasp grasp-label scene {name}, seed {seed}",
                    f"labels: {LABELS_FILE}; label 1 table, 20 + 10 k object k",
                ),
            )
        )

        grasps = []
        for k in range(n_obj):
            kind, vertical, _ = specs[k]
            cand, row = chosen[k]
            p_cam = pts32[row]
            p_world = world[row]
            label_w, approach_w, is_vertical = exact_label(p_world, cand.normal, cand.edge, base)
            assert is_vertical == vertical, (si, k)
            noisy_w, angle = _noisy(label_w, rng)
            label_c, noisy_c, approach_c = (rot.T @ label_w, rot.T @ noisy_w, rot.T @ approach_w)
            d = float(np.linalg.norm(p_world - base))
            grasps.append(
                {
                    "point": [float(c) for c in p_cam],
                    "label": _r(noisy_c),
                    "object": placed[k][0].name,
                    "kind": kind,
                    "synthetic": {
                        "exact_label": _r(label_c),
                        "noise_deg": round(angle, 6),
                        "grasp": "vertical" if vertical else "horizontal",
                        "approach": _r(approach_c),
                        "distance": round(d, 6),
                    },
                }
            )
            rec["label"].append(noisy_c)
            rec["exact"].append(label_c)
            rec["angle"].append(angle)
            rec["vertical"].append(vertical)
            rec["dist"].append(d)
            rec["kind"].append(kind)
        scenes_doc.append(
            {
                "name": name,
                "cloud": ply.name,
                "robot_base": _r(cam.to_camera(base[None])[0]),
                "up": _r(rot.T @ _Z),
                "grasps": grasps,
            }
        )

    doc = {
        "schema": SCHEMA,
        "version": VERSION,
        "frame": "cloud",
        "units": "metres",
        "generator": {
            "name": "topgrasp.learn.generate.generate",
            "seed": seed,
            "n_grasps": n_grasps,
            "resolution": list(resolution),
            "robot_base_world": list(ROBOT_BASE),
            "camera_position_world": list(CAMERA_POSITION),
            "camera_target_world": list(CAMERA_TARGET),
            "reach_boundary": REACH_BOUNDARY,
            "note": "world frame: z up, table top z = 0; see the docstring of "
            "topgrasp.learn.generate for the label rule",
        },
        "scenes": scenes_doc,
    }
    labels_json = out / LABELS_FILE
    with new_folder(out), output_set():  # the clouds and their labels: one data set
        for ply, kept, comments in clouds:
            write_cloud(ply, kept, comments=comments, coordinates="float")
        with atomic_output(labels_json) as tmp:
            tmp.write_text(_dump(doc), encoding="utf-8")
    return Generated(
        labels_json=labels_json,
        clouds=tuple(ply for ply, _, _ in clouds),
        labels=np.array(rec["label"]),
        exact_labels=np.array(rec["exact"]),
        noise_deg=np.array(rec["angle"]),
        vertical=np.array(rec["vertical"]),
        distances=np.array(rec["dist"]),
        kinds=tuple(rec["kind"]),
    )
