"""One declaration per stage option: its default, meaning and allowed values.

Every stage's Config dataclass declares its fields with `option(...)`. That single
declaration drives YAML validation, `--set stage.key=value`, `topgrasp stages show` and
`topgrasp config show`, so the three can never disagree.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any

from topgrasp.errors import ConfigError


@dataclass(frozen=True)
class Constraint:
    doc: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None

    def describe(self, kind: str) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        article = "an" if kind[0] in "aeiou" else "a"
        if self.low is None and self.high is None:
            return f"{article} {kind}"
        lo = "-inf" if self.low is None else _num(self.low)
        hi = "inf" if self.high is None else _num(self.high)
        left = "(" if self.low is None or self.low_open else "["
        right = ")" if self.high is None or self.high_open else "]"
        return f"{article} {kind} in {left}{lo}, {hi}{right}"


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)


def option(
    default: Any,
    doc: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    choices: tuple[str, ...] | None = None,
) -> Any:
    """A dataclass field carrying its documentation and constraint."""
    c = Constraint(doc, low, high, low_open, high_open, choices)
    return field(default=default, metadata={"constraint": c})


def fields_of(config_cls: type) -> list[tuple[str, Any, type, bool, Constraint]]:
    """(name, default, base type, optional, constraint) for each option of a Config class."""
    hints = typing.get_type_hints(config_cls)
    out = []
    for f in dataclasses.fields(config_cls):
        base, optional = _unwrap(hints[f.name])
        out.append((f.name, f.default, base, optional, f.metadata["constraint"]))
    return out


def _unwrap(hint: Any) -> tuple[type, bool]:
    args = typing.get_args(hint)
    if args and type(None) in args:
        (base,) = [a for a in args if a is not type(None)]
        return base, True
    return hint, False


_KIND = {
    float: "float",
    int: "integer",
    bool: "boolean",
    str: "string",
    list: "4x4 rigid transform (four rows of four numbers)",
}


def allowed(base: type, optional: bool, c: Constraint) -> str:
    """What an option accepts, in words: "a float in (0, inf)", "one of 'a', 'b' or null"."""
    return c.describe(_KIND[base]) + (" or null" if optional else "")


def check_value(
    where: str, name: str, value: Any, base: type, optional: bool, c: Constraint
) -> Any:
    """The validated value, converted to the option's type, or a ConfigError in the one format."""
    from topgrasp.io.limits import quote

    # quote: the value may be anything a YAML file holds (a list its aliases make huge)
    bad = ConfigError(
        f"{where}: {quote(name)} must be {allowed(base, optional, c)}; got {quote(value)}"
    )
    if value is None:
        if optional:
            return None
        raise bad
    if base is bool:
        if not isinstance(value, bool):
            raise bad
        return value
    if base is str:
        if not isinstance(value, str) or (c.choices and value not in c.choices):
            raise bad
        return value
    if base is list:
        if not _is_rigid_transform(value):
            raise bad
        return [[float(x) for x in row] for row in value]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad
    if base is int:
        if isinstance(value, float) and not value.is_integer():
            raise bad
        value = int(value)
    else:
        try:
            value = float(value)
        except OverflowError:  # an integer beyond any float
            raise bad from None
        if not math.isfinite(value):  # .nan, .inf, 1e400: no option takes them
            raise bad
    if c.low is not None and (value < c.low or (c.low_open and value == c.low)):
        raise bad
    if c.high is not None and (value > c.high or (c.high_open and value == c.high)):
        raise bad
    return value


def build(config_cls: type, where: str, values: dict[str, Any]) -> Any:
    """A Config instance from a mapping; unknown keys and bad values are ConfigErrors."""
    from topgrasp.io.limits import quote

    known = {name: (base, opt, c) for name, _, base, opt, c in fields_of(config_cls)}
    unknown = sorted(set(values) - set(known), key=str)
    if unknown:
        valid = ", ".join(known) or "(this stage has no options)"
        raise ConfigError(f"{where}: unknown option {quote(unknown[0])}; valid options: {valid}")
    checked = {k: check_value(where, k, v, *known[k]) for k, v in values.items()}
    try:
        return config_cls(**checked)
    except ConfigError as e:  # a check across options, from __post_init__
        raise ConfigError(f"{where}: {e}") from None


def as_dict(cfg: Any) -> dict[str, Any]:
    return dataclasses.asdict(cfg)


def _is_rigid_transform(value: Any) -> bool:
    """A 4x4 list of numbers whose rotation is orthonormal (det +1) and last row 0 0 0 1."""
    import numpy as np

    try:
        m = np.array(value, dtype=float)
    except (TypeError, ValueError):
        return False
    if m.shape != (4, 4) or not np.isfinite(m).all():
        return False
    r = m[:3, :3]
    return bool(
        np.allclose(r.T @ r, np.eye(3), atol=1e-6)
        and np.linalg.det(r) > 0
        and np.allclose(m[3], [0, 0, 0, 1])
    )


def yaml_value(value: Any) -> str:
    """`value` as a config file spells it (true, null, [0.0, 1.0], 'text'): what a user
    reads beside the YAML, not Python's repr (True, None)."""
    import yaml

    text = yaml.safe_dump(value, default_flow_style=True, width=float("inf"))
    return text.removesuffix("...\n").strip()
