"""Synthetic depth-camera scenes of objects on a table, with ground truth.

    from topgrasp.synth import SCENES, render_scene, Camera, Noise, shapes
    cloud, gt = SCENES["seed_world"](seed)              # a bundled scene
    cloud, gt = render_scene([shapes.box(0.1, 0.05, 0.04).at(0.0, 0.0, 0.3)],
                             Camera.oblique(0.8, 40.0), Noise(), seed=0)

Clouds are organized (one row per pixel, NaN where nothing was seen) in the camera optical
frame; the ground truth (a JSON-able dict, schema "topgrasp.ground_truth") names the frame
of every quantity. shapes.py builds the objects (of meshes.py's meshes), render.py casts the
rays (open3d, imported on first render), scenes.py holds the bundled scenes and
`write_samples`, failure_modes.py the scenes of the ways real clutter goes wrong
(`write_failure_modes`).
"""

from topgrasp.synth import shapes
from topgrasp.synth.render import NO_NOISE, Camera, Noise, Room, object_label, render_scene
from topgrasp.synth.scenes import SCENES, write_failure_modes, write_samples

__all__ = [
    "SCENES",
    "NO_NOISE",
    "Camera",
    "Noise",
    "Room",
    "object_label",
    "render_scene",
    "shapes",
    "write_failure_modes",
    "write_samples",
]
