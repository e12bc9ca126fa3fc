"""The Python API: `topgrasp.detect`, the whole pipeline on a file or an array, in process.

It returns the grasps document exactly as `topgrasp detect` writes it to `<name>.grasps.json`
(schema `topgrasp.grasps`), as plain JSON types, so a script or notebook reads the same keys
the CLI's users read, and nothing is written. Errors are topgrasp's own
(`topgrasp.errors.ConfigError` for a bad config, `InputError` for an input it cannot use),
each with a one-line message naming the key or the input.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

#: input.path and input.format of a scene given as an array (there is no file).
ARRAY_PATH = "<array>"
ARRAY_FORMAT = "array"


def detect(source, config=None, *, overrides=None, colors=None) -> dict[str, Any]:
    """The grasps document of one scene.

    source : a PLY/PCD path (str or Path), or the points: an (N, 3) array, or (H, W, 3) for
        an organized grid, in metres (or `load.scale` units) in the sensor's frame, the sensor
        at the origin (the table's normal and every "up" are taken towards it); NaN rows
        are allowed and dropped by the crop stage, as in a file
    config : None (the defaults), a YAML file's path, a mapping as a YAML file holds, or a
        `topgrasp.config.PipelineConfig`
    overrides : as `--set`: a mapping {"hull.alpha": 0.05, "seed": 1} of values, or a list of
        "stage.option=value" strings; applied over `config`
    colors : with an array, its (N, 3) (or (H, W, 3)) colours, integers 0-255
    returns : the document as `topgrasp detect` writes it (dicts, lists, floats, str)
    """
    from topgrasp.io.results import scene_document
    from topgrasp.pipeline import PIPELINE, Context, check_config, run_stages, stages_after

    cfg = _config(config, overrides)
    check_config(cfg)  # the orientation model, before the scene, as the CLI does
    if isinstance(source, (str, Path)):
        if colors is not None:
            raise _input("colors: only with an array of points; a file carries its own")
        from topgrasp.io.scene_file import raw_scene

        scene, names = raw_scene(source), PIPELINE
    else:
        scene, names = _array_scene(source, colors, cfg), stages_after("load")
    scene = run_stages(scene, names, Context(cfg))
    # Through JSON, as the CLI writes it: the same types and the same rounding (floats are
    # written with repr, which round-trips), and NaN refused as the write stage refuses it.
    return json.loads(json.dumps(scene_document(scene, cfg.as_dict()), allow_nan=False))


def _config(config, overrides):
    from topgrasp.config import PipelineConfig, from_mapping, override, parse_override, read_yaml
    from topgrasp.errors import ConfigError

    if isinstance(config, PipelineConfig):
        raw, where = config.as_dict(), None
    elif config is None:
        raw, where = {}, None
    elif isinstance(config, (str, Path)):
        raw, where = read_yaml(config), str(config)
    elif isinstance(config, Mapping):
        raw, where = json.loads(json.dumps(config)), None  # a deep copy: the caller's stays
    else:
        raise ConfigError(
            f"config: expected a YAML file's path, a mapping or a "
            f"PipelineConfig; got {type(config).__name__}"
        )
    if overrides is None:
        items = []
    elif isinstance(overrides, Mapping):
        items = []
        for key, value in overrides.items():
            stage, dot, option = str(key).partition(".")
            if stage != "seed" and not (dot and option):
                raise ConfigError(f"overrides: {key!r}: expected 'stage.option' (or 'seed')")
            items.append((stage, option, value))
    elif isinstance(overrides, (list, tuple)):
        items = [parse_override(item) for item in overrides]
    else:
        raise ConfigError(
            f"overrides: expected a mapping or a list of 'stage.option=value'; "
            f"got {type(overrides).__name__}"
        )
    override(raw, items)
    return from_mapping(raw, where)


def _input(message: str):
    from topgrasp.errors import InputError

    return InputError(f"{ARRAY_PATH}: {message}")


def _array_scene(points, colors, cfg):
    """The scene the load stage would make of a file holding these points (row = index)."""
    from topgrasp.model import Cloud, Scene, Source, StageRun
    from topgrasp.stages.load import scaled

    start = time.perf_counter()
    try:
        pts = np.array(points, dtype=np.float64)  # a copy: the caller's array stays as it is
    except (TypeError, ValueError) as e:
        raise _input(f"points must be numbers ({e})") from None
    if pts.ndim not in (2, 3) or pts.shape[-1] != 3 or pts.size == 0:
        raise _input(
            f"points must be an (N, 3) or (H, W, 3) array with N, H, W >= 1; got shape {pts.shape}"
        )
    height, width = (pts.shape[0], pts.shape[1]) if pts.ndim == 3 else (1, len(pts))
    pts = pts.reshape(-1, 3)
    if not np.isfinite(pts).all(axis=1).any():
        raise _input(f"no finite points (all {len(pts)} have NaN or infinite coordinates)")
    rgb = None
    if colors is not None:
        raw = np.asarray(colors)
        if raw.size != pts.size or raw.shape[-1] != 3:
            raise _input(
                f"colors must have one (r, g, b) per point, shape {pts.shape}; got {raw.shape}"
            )
        if not np.issubdtype(raw.dtype, np.integer) or raw.min() < 0 or raw.max() > 255:
            raise _input("colors must be integers 0 to 255")
        rgb = raw.reshape(-1, 3).astype(np.uint8)
    digest = hashlib.sha256(pts.tobytes())
    if rgb is not None:
        digest.update(rgb.tobytes())
    cloud = Cloud(
        points=pts,
        index=np.arange(len(pts), dtype=np.int64),
        colors=rgb,
        width=width,
        height=height,
    )
    source = Source(
        path=ARRAY_PATH,
        sha256=digest.hexdigest(),
        format=ARRAY_FORMAT,
        n_points=len(pts),
        width=width,
        height=height,
        fields=("x", "y", "z") + (("red", "green", "blue") if rgb is not None else ()),
    )
    cloud = scaled(cloud, cfg["load"])
    return Scene(
        source=source, cloud=cloud, history=(StageRun("load", time.perf_counter() - start),)
    )
