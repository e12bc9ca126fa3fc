"""The bundled synthetic scenes: name -> (seed -> (Cloud, ground truth)).

World frame: z up, table top at z = 0, metres; clouds are in the camera optical frame.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from topgrasp.model import Cloud
from topgrasp.synth import shapes as S
from topgrasp.synth.render import BENCH_NOISE, Camera, render_scene

#: The report's camera (grasp-quality.md section 1): 1.5 m above the floor, the table top
#: 0.515 m above the floor, so 0.985 m above the table, looking straight down; 640 x 480,
#: 60 deg horizontal field of view (fx = fy = 554.26, cx = 319.5, cy = 239.5).
SEED_CAMERA_HEIGHT = 0.985


def seed_world_objects(variant: str = "bowl") -> list[S.Shape]:
    """The report's objects: coke can at (0, 0), 0.1 m wooden cube at (0, 0.15), and a bowl
    (outer radius 0.098 m, height 0.035 m) at (0, -0.15), or the banana in its place."""
    objects = [
        S.can().at(0.0, 0.0),
        S.box(0.1, 0.1, 0.1, name="wood_cube", color=S.COLORS["cube"]).at(0.0, 0.15),
    ]
    if variant == "bowl":
        objects.append(S.bowl(0.098, 0.035, 0.004).at(0.0, -0.15))
    elif variant == "banana":
        objects.append(S.banana().at(0.0, -0.15))
    else:
        raise ValueError(f"variant must be 'bowl' or 'banana'; got {variant!r}")
    return objects


def seed_world(seed: int = 0) -> tuple[Cloud, dict]:
    """The report's world: can, cube and bowl seen from 0.985 m straight above."""
    return render_scene(
        seed_world_objects("bowl"),
        Camera.looking_down(SEED_CAMERA_HEIGHT),
        BENCH_NOISE,
        seed,
        name="seed_world",
    )


def seed_world_banana(seed: int = 0) -> tuple[Cloud, dict]:
    """The report's banana variant: can, cube and banana seen from 0.985 m straight above."""
    return render_scene(
        seed_world_objects("banana"),
        Camera.looking_down(SEED_CAMERA_HEIGHT),
        BENCH_NOISE,
        seed,
        name="seed_world_banana",
    )


def seed_world_oblique(seed: int = 0) -> tuple[Cloud, dict]:
    """The report's objects seen obliquely: 0.9 m from the table centre, 35 deg from the
    vertical, from the -x side (so "up" is the table normal, no camera axis)."""
    camera = Camera.oblique(0.9, 35.0, azimuth_deg=-90.0)
    return render_scene(
        seed_world_objects("bowl"), camera, BENCH_NOISE, seed, name="seed_world_oblique"
    )


def clutter_objects() -> list[S.Shape]:
    """13 objects on the table, none touching: footprints at least 2 cm apart, four
    pairs closer than 3 cm (too close for a gripper finger on that side). Tall ones stand at
    the back (+y), away from the clutter camera, so every object stays visible."""
    d = np.radians
    return [
        S.can().at(-0.18, 0.15),
        S.cylinder(0.03, 0.20, name="bottle").at(0.02, 0.22),
        S.box(0.06, 0.06, 0.11, name="tall_box").at(-0.10, 0.18, d(15)),
        S.mug(0.04, 0.095, 0.004, 0.03).at(0.16, 0.20, d(200)),
        S.box(0.10, 0.06, 0.04, name="box").at(0.10, 0.09, d(25)),
        S.lshape(0.12, 0.10, 0.04, 0.05).at(0.27, 0.02, d(-20)),
        S.box(0.12, 0.08, 0.025, name="flat_box").at(-0.08, 0.02, d(-30)),
        S.bowl(0.07, 0.045, 0.004).at(-0.24, -0.02),
        S.cylinder(0.025, 0.07, name="short_cylinder").at(-0.16, -0.16),
        S.banana().at(0.05, -0.14, d(10)),
        S.box(0.05, 0.03, 0.03, name="small_box").at(0.175, -0.13, d(70)),
        S.box(0.08, 0.05, 0.06, name="medium_box").at(-0.04, -0.22, d(-10)),
        S.cylinder(0.035, 0.05, name="puck").at(0.30, -0.22),
    ]


def clutter(seed: int = 0) -> tuple[Cloud, dict]:
    """13 objects seen obliquely: 0.8 m from the table centre, 40 deg from the vertical."""
    camera = Camera.oblique(0.8, 40.0)
    return render_scene(clutter_objects(), camera, BENCH_NOISE, seed, name="clutter")


SCENES: dict[str, Callable[[int], tuple[Cloud, dict]]] = {
    "seed_world": seed_world,
    "seed_world_banana": seed_world_banana,
    "seed_world_oblique": seed_world_oblique,
    "clutter": clutter,
}


def write_samples(outdir, seed: int = 0, names=None) -> list[Path]:
    """Render the bundled scenes (all, or `names`) and write `<name>.ply` (binary PLY, the
    organized grid with colours and labels) and `<name>.gt.json` (the ground truth,
    pretty-printed, sorted keys) into outdir. Returns the paths written, in that order."""
    out = Path(outdir)
    written = []
    for name in names or SCENES:
        written += write_scene(out, name, *SCENES[name](seed), seed)
    return written


def write_failure_modes(outdir, seeds=range(3), kinds=None) -> list[Path]:
    """Render each failure-mode kind (failure_modes.FAILURE_MODES; all, or `kinds`) with each seed
    into outdir/<kind>/<kind>_s<seed>.ply and .gt.json: one eval category per kind."""
    from topgrasp.synth.failure_modes import FAILURE_MODES

    written = []
    for kind in kinds or FAILURE_MODES:
        for seed in seeds:
            written += write_scene(
                Path(outdir) / kind, f"{kind}_s{seed}", *FAILURE_MODES[kind](seed), seed
            )
    return written


def write_scene(out: Path, name: str, cloud: Cloud, gt: dict, seed: int) -> list[Path]:
    """`<name>.ply` and `<name>.gt.json` in `out` (created), written atomically."""
    from topgrasp.io.atomic import atomic_output, new_folder, output_set
    from topgrasp.io.clouds import write_cloud

    ply, js = out / f"{name}.ply", out / f"{name}.gt.json"
    with new_folder(out), output_set():  # a scene and its ground truth: replaced together
        # float coordinates: what a depth camera gives, and half the size of double
        write_cloud(
            ply,
            cloud,
            comments=(f"topgrasp synthetic scene {name}, seed {seed}", f"ground truth: {js.name}"),
            coordinates="float",
        )
        with atomic_output(js) as tmp:
            tmp.write_text(json.dumps(gt, indent=1, sort_keys=True) + "\n")
    return [ply, js]
