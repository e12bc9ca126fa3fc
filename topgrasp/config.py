"""The pipeline configuration: YAML -> validated, typed, per-stage Config objects.

A config file maps stage names to their options, plus the pipeline's `seed` and the
`gripper` the grasp and quality stages share:

    seed: 0
    gripper: {max_opening: 0.085, friction: 0.5}
    table: {distance_threshold: 0.01}
    hull: {backend: pcl, alpha: 0.1}

Options not given keep their defaults (configs/default.yaml lists them all). Unknown stages
and options, and bad values, are ConfigErrors naming the file, stage and key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from topgrasp.algorithms.collision import Gripper
from topgrasp.errors import ConfigError
from topgrasp.options import Constraint, allowed, as_dict, build, check_value, fields_of
from topgrasp.registry import STAGES

SEED = Constraint("the seed of every random choice: same input + config = same output", low=0)


@dataclass(frozen=True)
class PipelineConfig:
    seed: int = 0
    gripper: Gripper = Gripper()
    stages: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, stage: str) -> Any:
        return self.stages[stage]

    def as_dict(self) -> dict[str, Any]:
        return {"seed": self.seed, "gripper": as_dict(self.gripper),
                **{name: as_dict(cfg) for name, cfg in self.stages.items()}}


def resolve(path: str | Path | None = None, overrides: list[str] = ()) -> PipelineConfig:
    """Defaults, then the YAML file at `path`, then `--set stage.key=value` overrides."""
    raw = {} if path is None else read_yaml(path)
    for item in overrides:
        stage, key, value = parse_override(item)
        if stage == "seed":
            raw["seed"] = value
        else:
            section = raw.setdefault(stage, {})
            if not isinstance(section, dict):
                section = raw[stage] = {}
            section[key] = value
    return from_mapping(raw, None if path is None else str(path))


def read_yaml(path: str | Path) -> dict[str, Any]:
    import yaml

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{path}: no such config file")
    try:
        data = yaml.safe_load(p.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as e:
        problem = str(e).replace("\n", " ")
        raise ConfigError(f"{path}: not valid YAML ({problem})")
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a config must map stage names to options; "
                          f"got a {type(data).__name__}")
    return data


def from_mapping(raw: dict[str, Any], where: str | None = None) -> PipelineConfig:
    """A validated config from a mapping; `where` (the file) prefixes every error."""
    lead = "" if where is None else f"{where}: "
    unknown = sorted(set(raw) - set(STAGES) - {"seed", "gripper"}, key=str)
    if unknown:
        raise ConfigError(f"{lead}unknown stage {unknown[0]!r}; valid: seed, gripper, "
                          + ", ".join(STAGES))
    seed = check_value(f"{lead}config", "seed", raw.get("seed", 0), int, False, SEED)
    gripper = build(Gripper, f"{lead}gripper", _section(raw, "gripper", f"{lead}gripper"))
    stages = {name: build(info.Config, f"{lead}stage {name!r}",
                          _section(raw, name, f"{lead}stage {name!r}"))
              for name, info in STAGES.items()}
    return PipelineConfig(seed=seed, gripper=gripper, stages=stages)


def _section(raw: dict[str, Any], name: str, where: str) -> dict[str, Any]:
    values = raw.get(name) or {}
    if not isinstance(values, dict):
        raise ConfigError(f"{where} must map option names to values; got {values!r}")
    return values


def parse_override(item: str) -> tuple[str, str, Any]:
    """'table.distance_threshold=0.005' -> ('table', 'distance_threshold', 0.005)."""
    import yaml

    key, sep, text = item.partition("=")
    stage, dot, option = key.strip().partition(".")
    if not sep or (stage == "seed" and dot) or (stage != "seed" and not (dot and option)):
        raise ConfigError(f"--set {item!r}: expected stage.option=value (or seed=N)")
    try:
        value = yaml.safe_load(text) if text.strip() else None
    except yaml.YAMLError:
        value = text
    return stage, option, value


def describe(section: str) -> list[tuple[str, str, Any, str]]:
    """(option, allowed values, default, meaning) for each option of a stage or 'gripper'."""
    if section != "gripper" and section not in STAGES:
        raise ConfigError(f"unknown stage {section!r}; valid: gripper, " + ", ".join(STAGES))
    cls = Gripper if section == "gripper" else STAGES[section].Config
    return [(name, allowed(base, opt, c), default, c.doc)
            for name, default, base, opt, c in fields_of(cls)]


def to_yaml(cfg: PipelineConfig) -> str:
    import yaml

    return yaml.safe_dump(cfg.as_dict(), sort_keys=False, default_flow_style=False)

