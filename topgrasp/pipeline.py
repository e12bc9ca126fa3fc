"""Running stages: checks what each needs before any point is read, times each one."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

from topgrasp.config import PipelineConfig
from topgrasp.errors import StageError
from topgrasp.io.scene_file import raw_scene
from topgrasp.model import Scene, StageRun
from topgrasp.parallel import keep_freed_memory, one_blas_thread
from topgrasp.registry import STAGES, provided, providers

# The whole pipeline, in order; `write` runs only when there is somewhere to write to.
PIPELINE = tuple(name for name in STAGES if name != "write")


@dataclass(frozen=True)
class Context:
    """What every stage may read besides the scene: the config and where outputs go."""

    config: PipelineConfig
    output: Path | None = None

    @property
    def seed(self) -> int:
        return self.config.seed


def check_order(names, already=()) -> None:
    """StageError unless the stages run in pipeline order after `already`, each one's needs met.

    Re-running a stage, or running one out of order, would leave later results stale (point
    rows, outlines or metrics that no longer match), so it is refused.
    """
    order = list(STAGES)
    have = set(provided(already))
    done = list(already)
    for name in names:
        later = [s for s in done if order.index(s) >= order.index(name)]
        if later:
            last = max(later, key=order.index)
            after = "" if last == name else f", which comes after '{name}'"
            raise StageError(name, f"the scene has been through '{last}' already{after}; "
                                   f"stages run in pipeline order")
        missing = sorted(STAGES[name].requires - have)
        if missing:
            need = missing[0]
            raise StageError(name, f"needs '{need}', which stage "
                                   f"{' or '.join(repr(p) for p in providers(need))} provides; "
                                   f"run that first")
        have |= STAGES[name].provides
        done.append(name)


def check_config(config: PipelineConfig, names=PIPELINE) -> None:
    """ConfigError, before any scene is read, for a file the options of stages `names` name
    that the stage could not use (the orientation model: read only once a scene has grasps,
    a bad one would otherwise fail after the whole pipeline ran, or never)."""
    for name in names:
        check = STAGES[name].check
        if check is not None:
            check(config[name], config)


def run_stage(scene: Scene, name: str, ctx: Context) -> Scene:
    """`scene` after stage `name`; a scene that already failed passes through to `write`."""
    if scene.status != "ok" and name != "write":
        return scene
    check_order([name], scene.stages_run)
    start = time.perf_counter()
    out = STAGES[name].run(scene, ctx.config[name], ctx)
    return replace(out, history=scene.history + (StageRun(name, time.perf_counter() - start),))


def run_stages(scene: Scene, names, ctx: Context) -> Scene:
    """`scene` after each stage of `names` in turn (checked first, unless it already failed)."""
    if scene.status == "ok":
        check_order(names, scene.stages_run)
    keep_freed_memory()
    with one_blas_thread():
        for name in names:
            scene = run_stage(scene, name, ctx)
    return scene


def detect(path: str | Path, config: PipelineConfig, output: Path | None = None) -> Scene:
    """The whole pipeline on one file; writes the grasps JSON and report when `output` is set."""
    names = PIPELINE + (("write",) if output is not None else ())
    return run_stages(raw_scene(path), names, Context(config, output))
