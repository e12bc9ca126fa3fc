"""A depth camera looking at a table: one ray per pixel, axial noise, dropout, ground truth.

Frames:
- WORLD: z up, table top at z = 0, metres (where shapes.py places things).
- CAMERA: the optical frame, x right, y down, z forward (the viewing direction), metres,
  origin at the camera centre. The rendered cloud is in this frame, like a real sensor's.

The camera's pose is given by its position and a look-at target in the world; its image x
axis is horizontal (perpendicular to `up`). Looking straight down, where that is undefined,
the image's up is world +y, so p_cam = (x_w, -y_w, h - z_w) for a camera at height h above
the world origin (the convention of the bench scenes).

open3d is imported inside `render_scene` only (it costs ~1 s to import).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from topgrasp.model import Cloud
from topgrasp.synth import shapes as _shapes
from topgrasp.synth.shapes import Shape

SCHEMA = "topgrasp.ground_truth"
VERSION = 1
TABLE_LABEL = 1
FLOOR_LABEL = 0  # the floor is background, like pixels that see nothing


def object_label(k: int) -> int:
    """Label of object k (0, 1, 2, ...) in the labelled-scene convention: 20 + 10 k."""
    return 20 + 10 * k


@dataclass(frozen=True)
class Camera:
    """A pinhole depth camera.

    width, height : pixels; fx, fy, cx, cy : pixels (pixel (u, v) = column u, row v, the
    centre of the top-left pixel at (0, 0))
    position, target : (3,) world frame, metres; the optical axis runs from one to the other
    up : (3,) world direction that appears upwards in the image (default: world z)
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    position: tuple[float, float, float]
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)

    @classmethod
    def from_fov(
        cls,
        position,
        target=(0.0, 0.0, 0.0),
        width: int = 640,
        height: int = 480,
        hfov_deg: float = 60.0,
        up=(0.0, 0.0, 1.0),
    ) -> Camera:
        """Square pixels from a horizontal field of view (Gazebo's f = (W/2) / tan(hfov/2)),
        principal point at the image centre ((W-1)/2, (H-1)/2)."""
        f = (width / 2.0) / np.tan(np.radians(hfov_deg) / 2.0)
        return cls(
            width,
            height,
            float(f),
            float(f),
            (width - 1) / 2.0,
            (height - 1) / 2.0,
            _vec(position),
            _vec(target),
            _vec(up),
        )

    @classmethod
    def looking_down(cls, height: float, target=(0.0, 0.0, 0.0), **kw) -> Camera:
        """`height` metres straight above `target`, looking down (image up = world +y)."""
        t = np.asarray(target, float)
        return cls.from_fov(t + [0.0, 0.0, height], t, **kw)

    @classmethod
    def oblique(
        cls,
        distance: float,
        tilt_deg: float,
        azimuth_deg: float = 0.0,
        target=(0.0, 0.0, 0.0),
        **kw,
    ) -> Camera:
        """`distance` metres from `target`, its optical axis `tilt_deg` from the vertical;
        azimuth 0 puts the camera on the world -y side of the target (looking towards +y),
        positive azimuth turns it counter-clockwise about world z."""
        tilt, az = np.radians(tilt_deg), np.radians(azimuth_deg)
        back = np.array([np.sin(az) * np.sin(tilt), -np.cos(az) * np.sin(tilt), np.cos(tilt)])
        t = np.asarray(target, float)
        return cls.from_fov(t + distance * back, t, **kw)

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) camera -> world rotation; columns = the optical x, y, z axes in the world."""
        z = np.subtract(self.target, self.position)
        if not np.linalg.norm(z) > 0:
            raise ValueError("Camera: position and target must differ")
        z = z / np.linalg.norm(z)
        x = np.cross(z, self.up)
        if np.linalg.norm(x) < 1e-9:  # looking along `up` (straight down): image up = +y
            x = np.cross(z, [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        return np.column_stack([x, y, z])

    @property
    def pose(self) -> np.ndarray:
        """(4, 4) camera -> world: p_world = R p_cam + position."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position
        return m

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) camera frame -> (N, 3) world frame."""
        return points @ self.rotation.T + np.asarray(self.position, float)

    def to_camera(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) world frame -> (N, 3) camera frame."""
        return (points - np.asarray(self.position, float)) @ self.rotation

    def ray_directions(self) -> np.ndarray:
        """(H*W, 3) float64, camera frame, one ray per pixel in row-major order, scaled so
        that z = 1 (a hit at ray parameter t has depth z = t)."""
        v, u = np.mgrid[0 : self.height, 0 : self.width]
        return np.column_stack(
            [
                ((u - self.cx) / self.fx).ravel(),
                ((v - self.cy) / self.fy).ravel(),
                np.ones(self.width * self.height),
            ]
        )

    def to_json(self) -> dict:
        return {
            "model": "pinhole",
            "frame": "camera optical: x right, y down, z forward",
            "width": self.width,
            "height": self.height,
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
            "position_world": list(self.position),
            "target_world": list(self.target),
            "up_world": list(self.up),
            "pose": {"from": "camera", "to": "world", "matrix": self.pose.tolist()},
        }


@dataclass(frozen=True)
class Noise:
    """Sensor noise: Gaussian depth error along each ray with sigma = sigma_at_1m * z^2
    (z = depth, metres), and a fraction `dropout` of all pixels set to NaN at random."""

    sigma_at_1m: float = 0.0015
    dropout: float = 0.005

    def __post_init__(self):
        if not self.sigma_at_1m >= 0.0:
            raise ValueError(f"Noise: sigma_at_1m must be >= 0; got {self.sigma_at_1m!r}")
        if not 0.0 <= self.dropout <= 1.0:
            raise ValueError(f"Noise: dropout must be in [0, 1]; got {self.dropout!r}")


#: The bench scenes' sensor (and every scene topgrasp synth makes): 1.5 mm depth noise at
#: 1 m (growing with z^2), 0.5 % dropout.
BENCH_NOISE = Noise(sigma_at_1m=0.0015, dropout=0.005)


NO_NOISE = Noise(0.0, 0.0)


@dataclass(frozen=True)
class Room:
    """What surrounds the objects: the table (top at world z = 0) and the floor (None: none)."""

    table: Shape = field(default_factory=_shapes.table)
    floor: Shape | None = field(default_factory=_shapes.floor)


def _vec(v) -> tuple[float, float, float]:
    x, y, z = (float(c) for c in np.asarray(v, float).reshape(3))
    return x, y, z


def _cast(
    camera: Camera, vertices: np.ndarray, triangles: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First hit of every pixel's ray with the mesh.

    vertices (V, 3) float64 world, triangles (T, 3) int64.
    returns depth (H*W,) float64 (inf: no hit), primitive (H*W,) int64 (-1: no hit) and the
    rays' directions (H*W, 3) in the camera frame (z = 1).
    """
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(vertices.astype(np.float32)), o3d.core.Tensor(triangles.astype(np.uint32))
    )
    d_cam = camera.ray_directions()
    rot = camera.rotation
    origin = np.asarray(camera.position, float)
    d_world = d_cam @ rot.T
    rays = np.hstack([np.broadcast_to(origin, d_world.shape), d_world]).astype(np.float32)
    ans = scene.cast_rays(o3d.core.Tensor(rays))
    prim = ans["primitive_ids"].numpy().astype(np.int64)
    hit = prim != o3d.t.geometry.RaycastingScene.INVALID_ID
    prim[~hit] = -1
    depth = np.full(len(d_cam), np.inf)
    # Embree works in float32 (~1e-7 m error); redo the ray-plane intersection of the hit
    # triangle in float64 so noiseless points lie exactly on the analytic surfaces.
    tri = vertices[triangles[prim[hit]]]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    dn = np.einsum("ij,ij->i", n, d_world[hit])
    t32 = ans["t_hit"].numpy()[hit].astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t64 = np.einsum("ij,ij->i", n, tri[:, 0] - origin) / dn
    grazing = ~np.isfinite(t64) | (np.abs(t64 - t32) > 1e-4)
    depth[hit] = np.where(grazing, t32, t64)
    return depth, prim, d_cam


def render_scene(
    objects: Sequence[Shape],
    camera: Camera,
    noise: Noise = Noise(),
    seed: int = 0,
    *,
    room: Room | None = None,
    name: str = "scene",
    distractors: Sequence[Shape] = (),
) -> tuple[Cloud, dict]:
    """Render objects standing on the table as an organized depth-camera cloud.

    objects : shapes placed in the world (Shape.at); object k gets label 20 + 10 k
    distractors : shapes that are no tabletop objects (a robot arm, furniture), seen with
             the background label 0
    returns the Cloud and its ground truth (a JSON-able dict, see `ground_truth`):
      points (H*W, 3) float64, camera frame, metres, row-major pixels; NaN where the ray
             hits nothing or the pixel dropped out
      index  arange(H*W); colors (H*W, 3) uint8 (0 where NaN); labels (H*W,) int64
             (0 nothing / floor, 1 table, 20 + 10 k object k)
      width, height : the image size
    The same arguments and seed give bit-identical clouds.
    """
    room = room or Room()
    floor = [room.floor] if room.floor is not None else []
    parts = [room.table] + floor + list(distractors) + list(objects)
    part_label = np.array(
        [TABLE_LABEL]
        + [FLOOR_LABEL] * (len(floor) + len(distractors))
        + [object_label(k) for k in range(len(objects))],
        np.int64,
    )
    vertices = np.vstack([p.world_vertices() for p in parts])
    first = np.cumsum([0] + [len(p.vertices) for p in parts])  # each part's first vertex
    triangles = np.vstack([p.triangles + f for p, f in zip(parts, first)])
    tri_part = np.repeat(np.arange(len(parts)), [len(p.triangles) for p in parts])
    part_color = np.array([p.color for p in parts], float)

    depth, prim, d_cam = _cast(camera, vertices, triangles)
    hit = prim >= 0
    n_pix = len(depth)

    # Noise: draw for every pixel (hit or not), so the random stream does not depend on
    # the geometry and one seed perturbs the same pixels in every scene.
    rng = np.random.default_rng(seed)
    gauss = rng.standard_normal(n_pix)
    dropped = rng.random(n_pix) < noise.dropout
    z = np.where(hit, depth, np.nan)
    z = z + noise.sigma_at_1m * z**2 * gauss  # along the ray: d_cam scales with z
    valid = hit & ~dropped
    points = np.full((n_pix, 3), np.nan)
    points[valid] = d_cam[valid] * z[valid, None]

    part = tri_part[prim[valid]]  # what each valid pixel sees: index into parts
    labels = np.zeros(n_pix, np.int64)
    labels[valid] = part_label[part]
    # Colour: the part's colour shaded by the angle between ray and face (Lambert, light at
    # the camera) so the cloud looks like something in a viewer.
    tri_v = vertices[triangles[prim[valid]]]
    normal = np.cross(tri_v[:, 1] - tri_v[:, 0], tri_v[:, 2] - tri_v[:, 0])
    d_world = d_cam[valid] @ camera.rotation.T
    cos = np.abs(np.einsum("ij,ij->i", normal, d_world)) / (
        np.linalg.norm(normal, axis=1) * np.linalg.norm(d_world, axis=1)
    )
    color = part_color[part]
    world = camera.to_world(d_cam[valid] * depth[valid, None])  # where each ray hit, exactly
    for k, p in enumerate(parts):
        if p.print is not None:
            on = np.flatnonzero(part == k)
            color[on[p.printed_at(world[on])]] = p.print_color
    colors = np.zeros((n_pix, 3), np.uint8)
    colors[valid] = np.clip(color * (0.35 + 0.65 * cos[:, None]), 0, 255).round().astype(np.uint8)

    cloud = Cloud(
        points=points,
        index=np.arange(n_pix, dtype=np.int64),
        colors=colors,
        labels=labels,
        width=camera.width,
        height=camera.height,
    )
    seen = np.bincount(part, minlength=len(parts))  # valid pixels of each part
    gt = ground_truth(
        name,
        objects,
        camera,
        noise,
        seed,
        room,
        labels,
        int(np.count_nonzero(valid)),
        int(seen[1]) if floor else 0,
        distractors,
        seen[1 + len(floor) : 1 + len(floor) + len(distractors)],
    )
    return cloud, gt


def _outline_json(shape: Shape) -> dict | None:
    if shape.top_outline is None:
        return None
    ext, holes = shape.top_outline
    return {
        "frame": "world",
        "exterior": shape.to_world_2d(ext).tolist(),
        "holes": [shape.to_world_2d(h).tolist() for h in holes],
    }


def _plane_in_camera(camera: Camera, height: float) -> dict:
    """The horizontal world plane z = height in the camera frame, n . p + d = 0, with n
    pointing towards the camera (d > 0 while the camera is above the plane)."""
    normal = camera.rotation.T @ [0.0, 0.0, 1.0]
    offset = float(np.asarray(camera.position)[2] - height)
    return {
        "frame": "camera",
        "normal": normal.tolist(),
        "offset": offset,
        "equation": "normal . p + offset = 0; normal points towards the camera",
    }


def _pose_json(shape: Shape) -> dict:
    return {
        "frame": "world",
        "x": shape.x,
        "y": shape.y,
        "yaw": shape.yaw,
        "base": shape.base,
        "roll": shape.roll,
        "pitch": shape.pitch,
        "matrix": shape.pose.tolist(),
        "matrix_note": "object -> world; object frame: z up, base at z = 0",
    }


def ground_truth(
    name: str,
    objects: Sequence[Shape],
    camera: Camera,
    noise: Noise,
    seed: int,
    room: Room,
    labels: np.ndarray,
    n_valid: int,
    n_floor: int,
    distractors: Sequence[Shape] = (),
    n_distractor=(),
) -> dict:
    """The scene's ground truth as a JSON-able dict (every quantity names its frame).

    labels : (H*W,) the rendered labels; n_valid, n_floor : finite points, floor points;
    n_distractor : the points of each distractor
    """
    objs = []
    for k, shape in enumerate(objects):
        label = object_label(k)
        level = shape.top_outline is not None and not shape.tilted_
        highest = shape.top_z if not shape.tilted_ else float(shape.world_vertices()[:, 2].max())
        top = {
            "height": highest,
            "height_note": "metres above the table along world z; for a top that is not "
            "flat and level (a banana, a tilted box) its highest point",
            "flat": level,
            "outline": _outline_json(shape) if level else None,
            "circle": None,
            "plane_camera": _plane_in_camera(camera, shape.top_z) if level else None,
        }
        if shape.top_circle is not None and level:
            outer, inner = shape.top_circle
            top["circle"] = {
                "frame": "world",
                "center": [shape.x, shape.y],
                "radius": outer,
                "inner_radius": inner,
            }
        fp = shape.footprint()
        objs.append(
            {
                "id": k,
                "label": label,
                "name": shape.name,
                "type": shape.type,
                "params": dict(shape.params),
                "color": list(shape.color),
                "print": None
                if shape.print is None
                else {"pattern": shape.print, "color": list(shape.print_color)},
                "pose": _pose_json(shape),
                "graspable": shape.graspable,
                "top": top,
                "footprint": {
                    "frame": "world",
                    "exterior": np.asarray(fp.exterior.coords)[:-1].tolist(),
                },
                "n_points": int(np.count_nonzero(labels == label)),
            }
        )
    t = room.table
    return {
        "schema": SCHEMA,
        "version": VERSION,
        "name": name,
        "frames": {
            "camera": "optical: x right, y down, z forward, metres; the cloud's frame",
            "world": "z up, table top at z = 0, metres; p_world = pose @ p_camera",
        },
        "units": "metres, radians",
        "seed": int(seed),
        "camera": camera.to_json(),
        "noise": {
            "model": "gaussian along the ray, sigma = sigma_at_1m * z^2 (z = depth, "
            "m); a random fraction `dropout` of all pixels set to NaN",
            "sigma_at_1m": noise.sigma_at_1m,
            "dropout": noise.dropout,
        },
        "cloud": {
            "frame": "camera",
            "width": camera.width,
            "height": camera.height,
            "order": "row-major pixels, index = v * width + u",
            "n_valid": int(n_valid),
            "n_nan": int(len(labels) - n_valid),
            "labels": {
                "0": "nothing (NaN), dropped or floor",
                "1": "table",
                "20 + 10 k": "object k",
            },
        },
        "table": {
            "label": TABLE_LABEL,
            "plane_camera": _plane_in_camera(camera, 0.0),
            "plane_world": {"frame": "world", "normal": [0.0, 0.0, 1.0], "offset": 0.0},
            "size": [t.params["sx"], t.params["sy"]],
            "thickness": t.params["thickness"],
            "outline": _outline_json(t),
            "n_points": int(np.count_nonzero(labels == TABLE_LABEL)),
        },
        "floor": None
        if room.floor is None
        else {
            "label": FLOOR_LABEL,
            "z_world": room.floor.top_height,
            "note": "a plane below the table; its points carry the background label 0",
            "n_points": int(n_floor),
        },
        "objects": objs,
        "distractors": [
            {
                "name": d.name,
                "type": d.type,
                "params": dict(d.params),
                "pose": _pose_json(d),
                "label": FLOOR_LABEL,
                "n_points": int(n),
            }
            for d, n in zip(distractors, n_distractor)
        ],
    }
