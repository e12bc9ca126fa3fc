"""orientation: the closing direction a trained model predicts from the local geometry.

The second seed document's method (topgrasp/learn): given a model from `topgrasp learn
train`, each grasp also gets the closing direction the model predicts at its two contacts
from the k nearest points of its object (their sign-free mean), the approach the document's
section III.A derives from it (in the vertical plane through the robot's base and the
grasp), and the angle between
the prediction and the geometric grasp's closing axis, reported beside the geometric grasp.
The model measures from the point it was trained with (its `base`): the robot's base, the
origin of `robot.sensor_to_robot`, or the sensor. A robot-base model without that transform
is refused before any scene is read: with the sensor standing in for the base, every grasp
lies about 1 m from it, beyond the 0.2 to 0.6 m its examples span, and the answers were
mostly the far examples' vertical pinches (issue 11). The sign-free model is otherwise the
same in every frame (its local frame comes from the geometry, the sensor and the base), so
the input frame needs no other transform; "up", for the approach, is the table's normal.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.orientation import robot_base, sign_free_mean
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    model: str | None = option(
        None,
        "a model file from 'topgrasp learn train'; null: no "
        "learned orientation (the stage does nothing)",
    )


def check(cfg: Config, config) -> None:
    """ConfigError naming the key and the file unless `cfg.model` is None or a model file
    that loads and whose base the config places (run() reads it again: it is small, and the
    run stays a pure function of the config). `config` is the whole PipelineConfig."""
    if cfg.model is None:
        return
    from topgrasp.errors import ConfigError, InputError
    from topgrasp.learn.experiment import load_model

    try:
        model = load_model(cfg.model)
    except InputError as e:
        raise ConfigError(f"orientation.model: {e}") from None
    if model["base"] == "robot" and config.robot.sensor_to_robot is None:
        raise ConfigError(
            f"orientation.model: {cfg.model} was trained with each scene's robot "
            f"base and predicts from the distance and direction to it; give "
            f"robot.sensor_to_robot (the sensor -> robot transform) to place it"
        )


def run(scene, cfg: Config, ctx):
    if cfg.model is None:
        return scene
    from topgrasp.learn.experiment import approach_for, load_model, predict_closing
    from topgrasp.learn.models import angle_error_deg

    model = load_model(cfg.model)
    base = (
        robot_base(ctx.config.robot.sensor_to_robot) if model["base"] == "robot" else np.zeros(3)
    )  # the sensor: the cloud frame's origin
    up = scene.table.normal
    objects = []
    for obj in scene.objects:
        if not obj.grasps:
            objects.append(obj)
            continue
        # At the two contacts, not the centre: the model learned from grasp points on rims
        # and top edges, where a finger touches; a top's centre is flat, its first principal
        # component any direction in the top (on clutter.ply the centre's answers were 31
        # degrees from the geometric closing within the 0.35 m reach, the contacts' 10).
        contacts = np.concatenate([g.contacts for g in obj.grasps])
        per_contact = predict_closing(model, scene.cloud.points[obj.index], contacts, base)
        predicted = sign_free_mean(per_contact.reshape(-1, 2, 3))
        grasps = []
        for g, closing in zip(obj.grasps, predicted):
            approach = approach_for(closing, g.center, base, up)
            grasps.append(
                replace(
                    g,
                    learned={
                        "closing": closing.tolist(),
                        "approach": None if approach is None else approach.tolist(),
                        "angle_to_geometric_deg": float(
                            angle_error_deg(closing[None], g.closing[None])[0]
                        ),
                        "model": str(cfg.model),
                    },
                )
            )
        objects.append(replace(obj, grasps=tuple(grasps)))
    return replace(scene, objects=tuple(objects))
