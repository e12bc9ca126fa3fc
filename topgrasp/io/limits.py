"""The bounds every reader keeps, so that no input file can exhaust memory or time.

A reader turns bytes into Python objects or arrays. What it allocates must follow from what
the file really holds (a small multiple of its bytes), never from what a header or a count
in it promises: such a promise is checked against the file's size before anything is
allocated for it. Text that is parsed whole into Python objects (JSON, YAML, a PLY header)
is bounded by size and nesting depth; error messages quote at most `QUOTE` characters of a
value, so that building a message never costs more than the value's first bytes.
"""

from __future__ import annotations

from typing import Any

#: The most bytes of text parsed whole into Python objects: a JSON document, a YAML config,
#: a PLY header (a stage file's header carries a grasps document). Python objects take up to
#: ~25 times the bytes of the JSON they come from ("[[],[],...]"), so a parse stays within
#: ~400 MB, and checking a grasps document against its schema (jsonschema, ~1.5 s a MB)
#: within ~25 s. Real documents are far smaller: a 640x480 scan's grasps JSON is < 1 MB.
MAX_TEXT_BYTES = 16 * 2**20

#: The deepest nesting of lists and mappings read from JSON or YAML. topgrasp's documents
#: nest 8 deep at most; Python's parsers recurse once per level and would hit the
#: interpreter's recursion limit (RecursionError) near 1000.
MAX_DEPTH = 100

#: The most values a YAML config may expand to, aliases counted as what they repeat (a
#: config has about 70; a "billion laughs" of 412 bytes expands to 10^9).
MAX_YAML_VALUES = 100_000

#: The largest coordinate magnitude read (clouds, grasp labels). A tabletop scene spans
#: metres (thousands in mm); the pipeline's grids and histograms over a scene grow with its
#: extent (a point at 1e9 took 7 GB), and 1e30 overflows its voxel numbers. Non-finite
#: coordinates are no coordinates: NaN rows stay, as before, and the crop drops them.
MAX_COORDINATE = 1e6

#: The most characters of a value an error message quotes.
QUOTE = 60


def deeper_than(value: Any, limit: int) -> bool:
    """Whether lists and dicts nest in `value` more than `limit` deep; without recursion, so
    it can look at what recursive code (jsonschema, repr, json.dumps) would overflow on."""
    stack = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, (list, dict)):
            if depth >= limit:
                return True
            stack.extend(
                (child, depth + 1) for child in (item.values() if isinstance(item, dict) else item)
            )
    return False


def quote(value: Any, limit: int = QUOTE) -> str:
    """repr(value), cut to `limit` characters, without building the repr of a value too large
    to print (a YAML alias bomb's list holds billions of items by reference)."""
    text = _bounded_repr(value, limit + 1)
    return text if len(text) <= limit else text[: limit - 3] + "..."


_BRACKETS: dict[type, str] = {list: "[]", tuple: "()", dict: "{}"}


def _bounded_repr(value: Any, budget: int) -> str:
    """repr of `value`, its lists, tuples and dicts walked only until about `budget`
    characters are written (each level costs one, so recursion stops within `budget`)."""
    brackets = _BRACKETS.get(type(value))
    if brackets is None:
        return repr(value[:budget]) if isinstance(value, str) else repr(value)
    items = value.items() if isinstance(value, dict) else value
    parts, used = [], 1
    for item in items:
        if used >= budget:
            parts.append("...")
            break
        if isinstance(value, dict):
            text = (
                f"{_bounded_repr(item[0], budget - used)}: {_bounded_repr(item[1], budget - used)}"
            )
        else:
            text = _bounded_repr(item, budget - used)
        parts.append(text)
        used += len(text) + 2
    return brackets[0] + ", ".join(parts) + brackets[1]
