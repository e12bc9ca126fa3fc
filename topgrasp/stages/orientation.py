"""orientation: the closing direction a trained model predicts from the local geometry.

The second seed document's method (topgrasp/learn): given a model from `topgrasp learn
train`, each grasp also gets the closing direction the model predicts at its centre from
the k nearest points of its object, the approach the document's section III.A derives from
it (in the vertical plane through the robot's base and the grasp), and the angle between
the prediction and the geometric grasp's closing axis, reported beside the geometric grasp.
The robot's base is the origin of `write.sensor_to_robot` when it is given, else the sensor.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    model: str | None = option(None, "a model file from 'topgrasp learn train'; null: no "
                                     "learned orientation (the stage does nothing)")


def check(cfg: Config) -> None:
    """ConfigError naming the key and the file unless `cfg.model` is None or a model file
    that loads (run() reads it again: it is small, and the run stays a pure function of
    the config)."""
    if cfg.model is None:
        return
    from topgrasp.errors import ConfigError, InputError
    from topgrasp.learn.experiment import load_model

    try:
        load_model(cfg.model)
    except InputError as e:
        raise ConfigError(f"orientation.model: {e}") from None


def run(scene, cfg: Config, ctx):
    if cfg.model is None:
        return scene
    from topgrasp.learn.experiment import approach_for, load_model, predict_closing
    from topgrasp.learn.models import angle_error_deg

    model = load_model(cfg.model)
    base = _robot_base(ctx.config["write"].sensor_to_robot)
    up = scene.table.normal
    objects = []
    for obj in scene.objects:
        if not obj.grasps:
            objects.append(obj)
            continue
        centres = np.array([g.center for g in obj.grasps])
        predicted = predict_closing(model, scene.cloud.points[obj.index], centres, base)
        grasps = []
        for g, closing in zip(obj.grasps, predicted):
            approach = approach_for(closing, g.center, base, up)
            grasps.append(replace(g, learned={
                "closing": closing.tolist(),
                "approach": None if approach is None else approach.tolist(),
                "angle_to_geometric_deg": float(angle_error_deg(closing[None],
                                                                g.closing[None])[0]),
                "model": str(cfg.model)}))
        objects.append(replace(obj, grasps=tuple(grasps)))
    return replace(scene, objects=tuple(objects))


def _robot_base(sensor_to_robot) -> np.ndarray:
    """(3,) the robot frame's origin in the sensor (input) frame; the sensor without one."""
    if sensor_to_robot is None:
        return np.zeros(3)
    T = np.array(sensor_to_robot)
    return -T[:3, :3].T @ T[:3, 3]
