"""Reading JSON that a user hands topgrasp: one helper that every JSON reader uses.

Python's `json` trusts its input: it recurses once per nesting level (a RecursionError at
~1000), reads files of any size, turns `1e999` into inf and `NaN` into nan, and refuses
integers of more than 4300 digits with a ValueError. Here each of those is an InputError
naming the file: the size before reading, the depth (at most MAX_DEPTH) as parsed.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from topgrasp.errors import InputError
from topgrasp.io.limits import MAX_DEPTH, MAX_TEXT_BYTES, deeper_than


def read_json(path: str | Path, *, allow_nan: bool = False) -> Any:
    """The JSON value in the file at `path`; InputError (one line, starting with the path)
    when it is missing, unreadable, larger than MAX_TEXT_BYTES or not valid JSON.

    allow_nan : accept NaN, Infinity and numbers too large for a float; only for documents
                that topgrasp writes with them (eval reports, models), never for a user's.
    """
    p = Path(path)
    try:
        if p.is_file() and p.stat().st_size > MAX_TEXT_BYTES:
            raise InputError(
                f"{path}: {p.stat().st_size} bytes; topgrasp reads JSON files "
                f"of at most {MAX_TEXT_BYTES} bytes"
            )
        data = p.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from None
    return parse_json(data, str(path), allow_nan=allow_nan)


def parse_json(data: bytes | str, where: str, *, allow_nan: bool = False) -> Any:
    """The JSON value of `data` (bytes are UTF-8); InputError starting with `where`."""
    raw = data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data
    if len(raw) > MAX_TEXT_BYTES:
        raise InputError(
            f"{where}: {len(raw)} bytes of JSON; topgrasp reads at most {MAX_TEXT_BYTES}"
        )
    deep = InputError(f"{where}: JSON nested more than {MAX_DEPTH} deep")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{where}: not UTF-8 text") from None
    hooks: dict[str, Any] = (
        {} if allow_nan else {"parse_constant": _no_constant, "parse_float": _finite}
    )
    try:
        value = json.loads(text, **hooks)
    except json.JSONDecodeError as e:
        raise InputError(
            f"{where}: not valid JSON: {e.msg} (line {e.lineno} column {e.colno})"
        ) from None
    except ValueError as e:  # _no_constant, _finite, or an integer of over 4300 digits
        problem = str(e).split(";")[0]
        raise InputError(f"{where}: not valid JSON: {problem}") from None
    except RecursionError:  # json's parser recurses once a level, and stops cleanly here
        raise deep from None
    if deeper_than(value, MAX_DEPTH):  # so that no code after this recurses too deep
        raise deep
    return value


def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text[:40]} is too large for a number")
    return value
