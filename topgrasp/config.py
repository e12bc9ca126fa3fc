"""The pipeline configuration: YAML -> validated, typed, per-stage Config objects.

A config file maps stage names to their options, plus the pipeline's `seed`, the
`gripper` the grasp and quality stages share, the `robot` the write and orientation
stages place grasps for, and how `sim` (topgrasp sim, eval --simulate) tries grasps:

    seed: 0
    gripper: {max_opening: 0.085, friction: 0.5}
    robot: {sensor_to_robot: null}
    sim: {grip_force: 20.0}
    table: {distance_threshold: 0.01}
    hull: {backend: pcl, radius: 0.1}

Options not given keep their defaults (configs/default.yaml lists them all). Unknown stages
and options, and bad values, are ConfigErrors naming the file, stage and key.
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

from topgrasp.errors import ConfigError
from topgrasp.gripper import Gripper
from topgrasp.io.limits import MAX_DEPTH, MAX_YAML_VALUES, quote
from topgrasp.options import Constraint, allowed, as_dict, build, check_value, fields_of
from topgrasp.registry import STAGES
from topgrasp.robot import Robot
from topgrasp.simulation import Simulation

#: The largest config file read: configs/default.yaml, every option, is 1.2 KB, and PyYAML
#: (pure Python) parses about a megabyte a second.
MAX_CONFIG_BYTES = 2**20

#: The sections that are not a stage's, besides `seed`.
SECTIONS: dict[str, type] = {"gripper": Gripper, "robot": Robot, "sim": Simulation}

SEED = Constraint("the seed of every random choice: same input + config = same output", low=0)


@dataclass(frozen=True)
class PipelineConfig:
    seed: int = 0
    gripper: Gripper = Gripper()
    robot: Robot = Robot()
    sim: Simulation = Simulation()
    stages: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, stage: str) -> Any:
        return self.stages[stage]

    def as_dict(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "gripper": as_dict(self.gripper),
            "robot": as_dict(self.robot),
            "sim": as_dict(self.sim),
            **{name: as_dict(cfg) for name, cfg in self.stages.items()},
        }


def resolve(path: str | Path | None = None, overrides: Sequence[str] = ()) -> PipelineConfig:
    """Defaults, then the YAML file at `path`, then `--set stage.key=value` overrides."""
    raw = {} if path is None else read_yaml(path)
    override(raw, [parse_override(item) for item in overrides])
    return from_mapping(raw, None if path is None else str(path))


def override(raw: dict[str, Any], items) -> None:
    """Set each (stage, option, value) of `items` in the mapping `raw`, in place ("seed"
    with any option sets the seed)."""
    for stage, key, value in items:
        if stage == "seed":
            raw["seed"] = value
        else:
            section = raw.setdefault(stage, {})
            if not isinstance(section, dict):
                section = raw[stage] = {}
            section[key] = value


def read_yaml(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{path}: no such config file")
    if p.stat().st_size > MAX_CONFIG_BYTES:
        raise ConfigError(
            f"{path}: {p.stat().st_size} bytes; a config holds at most {MAX_CONFIG_BYTES}"
        )
    try:
        text = p.read_text()
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not valid YAML (not UTF-8 text)") from None
    data = load_yaml(text, str(path))
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{path}: a config must map stage names to options; got a {type(data).__name__}"
        )
    return data


def load_yaml(text: str, where: str) -> Any:
    """The value of YAML `text` (a config file, or a --set value); ConfigError starting with
    `where` for text that is not YAML, that repeats a key in a mapping (YAML forbids it;
    PyYAML keeps the last), that nests deeper than MAX_DEPTH (PyYAML recurses once per
    level), whose aliases expand to more than MAX_YAML_VALUES values (a "billion laughs": a
    few hundred bytes that expand to 10^9 strings) or make a value that holds itself."""
    import yaml

    try:
        _check_yaml_events(yaml.parse(text, Loader=yaml.SafeLoader), where)
        return yaml.load(text, Loader=_loader())
    except yaml.MarkedYAMLError as e:  # without PyYAML's multi-line snippet of the text
        mark = e.problem_mark
        at = f" at line {mark.line + 1} column {mark.column + 1}" if mark else ""
        raise ConfigError(
            f"{where}: not valid YAML ({(e.problem or e.context or '')[:200]}{at})"
        ) from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{where}: not valid YAML ({' '.join(str(e).split())[:300]})") from None
    except ValueError as e:  # an integer of more than 4300 digits
        raise ConfigError(f"{where}: not valid YAML ({str(e).split(';')[0]})") from None


def _check_yaml_events(events, where: str) -> None:
    """Raise ConfigError for YAML nested too deep or expanding to too many values, from its
    parse events: PyYAML's parser does not recurse, and an alias is counted as the values
    its anchor holds without building them."""
    import yaml

    held: dict[str, int] = {}  # anchor -> the values it holds, its own node included
    open_nodes: list[list] = [[None, 0]]  # [anchor, values so far] per open collection
    total = 0
    for event in events:
        if isinstance(event, yaml.AliasEvent):
            if any(anchor == event.anchor for anchor, _ in open_nodes):
                # a list or mapping holding itself: numpy spun on one until the kernel
                # killed it (a rigid transform option)
                raise ConfigError(
                    f"{where}: YAML alias *{event.anchor[:40]} inside "
                    f"what it names (a value that holds itself)"
                )
            count = held.get(event.anchor, 1)  # an unknown alias: the composer says so
        elif isinstance(event, (yaml.ScalarEvent, yaml.CollectionStartEvent)):
            count = 1
        elif isinstance(event, yaml.CollectionEndEvent):
            anchor, count = open_nodes.pop()
            if anchor is not None:
                held[anchor] = count
            open_nodes[-1][1] += count
            continue
        else:
            continue
        if isinstance(event, yaml.CollectionStartEvent):
            open_nodes.append([event.anchor, count])
            if len(open_nodes) - 1 > MAX_DEPTH:
                raise ConfigError(f"{where}: YAML nested more than {MAX_DEPTH} deep")
        else:
            open_nodes[-1][1] += count
            if isinstance(event, yaml.ScalarEvent) and event.anchor is not None:
                held[event.anchor] = 1
        total += count
        if total > MAX_YAML_VALUES:
            raise ConfigError(
                f"{where}: YAML of more than {MAX_YAML_VALUES} values (its "
                f"aliases repeat what they name)"
            )


@cache
def _loader() -> type:
    """PyYAML's safe loader, refusing repeated keys and reading every number a user writes.

    YAML 1.1 (PyYAML) reads 5e-3 and 1E3 as strings: a float needs a dot there. YAML 1.2
    and JSON read them as numbers, and so does this loader; everything else (1_000, 0x10,
    .5, +1, .inf, .nan) keeps PyYAML's meaning.
    """
    import re

    import yaml

    class Loader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value if isinstance(node, yaml.MappingNode) else ():
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # `<<: *defaults`: keys given beside it override its keys
                key = self.construct_object(key_node, deep=True)
                try:
                    repeated = key in seen
                except TypeError:  # unhashable: PyYAML's own error says so below
                    continue
                if repeated:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping",
                        node.start_mark,
                        f"found key {quote(key)} twice",
                        key_node.start_mark,
                    )
                seen.add(key)
            return super().construct_mapping(node, deep)

    Loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
        list("-+0123456789."),
    )
    return Loader


def from_mapping(raw: dict[str, Any], where: str | None = None) -> PipelineConfig:
    """A validated config from a mapping; `where` (the file) prefixes every error."""
    lead = "" if where is None else f"{where}: "
    unknown = sorted(set(raw) - set(STAGES) - {"seed", *SECTIONS}, key=str)
    if unknown:
        raise ConfigError(
            f"{lead}unknown stage {quote(unknown[0])}; valid: seed, "
            + ", ".join([*SECTIONS, *STAGES])
        )
    write = raw.get("write")
    if isinstance(write, dict) and "sensor_to_robot" in write:
        raise ConfigError(
            f"{lead}stage 'write': 'sensor_to_robot' has moved to a section of "
            f"its own: robot: {{sensor_to_robot: ...}}"
        )
    seed = check_value(f"{lead}config", "seed", raw.get("seed", 0), int, False, SEED)
    sections = {
        name: build(cls, f"{lead}{name}", _section(raw, name, f"{lead}{name}"))
        for name, cls in SECTIONS.items()
    }
    stages = {
        name: build(
            info.Config, f"{lead}stage {name!r}", _section(raw, name, f"{lead}stage {name!r}")
        )
        for name, info in STAGES.items()
    }
    return PipelineConfig(seed=seed, stages=stages, **sections)


def _section(raw: dict[str, Any], name: str, where: str) -> dict[str, Any]:
    values = raw.get(name) or {}
    if not isinstance(values, dict):
        raise ConfigError(f"{where} must map option names to values; got {quote(values)}")
    return values


def parse_override(item: str) -> tuple[str, str, Any]:
    """'table.distance_threshold=0.005' -> ('table', 'distance_threshold', 0.005)."""
    key, sep, text = item.partition("=")
    stage, dot, option = key.strip().partition(".")
    if not sep or (stage == "seed" and dot) or (stage != "seed" and not (dot and option)):
        raise ConfigError(
            naming=lambda n: (
                f"{n('overrides')} {quote(item)}: expected stage.option=value (or seed=N)"
            )
        )
    try:
        value = load_yaml(text, quote(item)) if text.strip() else None
    except ConfigError as e:
        if "not valid YAML" not in str(e):
            reason = str(e)  # `e` is unbound once the except block ends
            raise ConfigError(naming=lambda n: f"{n('overrides')} {reason}") from None
        value = text  # a string that YAML cannot read as one (pcl:1), as given
    return stage, option, value


def describe(section: str) -> list[tuple[str, str, Any, str]]:
    """(option, allowed values, default, meaning) for each option of a stage, 'gripper' or
    'robot'."""
    if section not in SECTIONS and section not in STAGES:
        raise ConfigError(f"unknown stage {section!r}; valid: " + ", ".join([*SECTIONS, *STAGES]))
    cls = SECTIONS[section] if section in SECTIONS else STAGES[section].Config
    return [
        (name, allowed(base, opt, c), default, c.doc)
        for name, default, base, opt, c in fields_of(cls)
    ]


def section_summary(section: str) -> str:
    """The first sentence of a config section's class docstring ('gripper' or 'robot'): what
    `topgrasp stages show` and docs/stages.md say of it."""
    first = inspect.cleandoc(SECTIONS[section].__doc__ or "").split("\n\n")[0]
    return " ".join(first.split()).rstrip(".")


def to_yaml(cfg: PipelineConfig) -> str:
    import yaml

    return yaml.safe_dump(cfg.as_dict(), sort_keys=False, default_flow_style=False)
