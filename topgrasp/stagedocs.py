"""docs/stages.md: every stage's paragraph (StageInfo.doc, from its module's docstring) and
its options with their defaults, allowed values and meaning, as `topgrasp stages show`
gives them. `make docs` writes the file; a test fails when it is out of date.

    python -m topgrasp.stagedocs docs/stages.md
"""

from __future__ import annotations

import sys
from pathlib import Path

from topgrasp.config import SECTIONS, describe, section_summary
from topgrasp.options import yaml_value
from topgrasp.registry import STAGES


def markdown() -> str:
    """The text of docs/stages.md."""
    lines = [
        "# The stages",
        "",
        "Generated from the stages' own documentation by `make docs`; "
        "`topgrasp stages show NAME` prints the same. The stages run in this order; "
        "a config file sets an option as `stage: {option: value}`, the command line as "
        "`--set stage.option=value`.",
        "",
    ]
    for name, info in STAGES.items():
        lines += [
            f"## {name}",
            "",
            f"{info.summary}.",
            "",
            f"needs: {_names(info.requires)}; gives: {_names(info.provides)}",
            "",
        ]
        lines += [info.doc, ""] if info.doc else []
        lines += _options(name)
    for section in SECTIONS:
        lines += [
            f"## {section}",
            "",
            f"{section_summary(section)}: the `{section}:` section of a config file.",
            "",
        ] + _options(section)
    return "\n".join(lines)


def _names(results: frozenset[str]) -> str:
    return ", ".join(f"`{r}`" for r in sorted(results)) or "-"


def _options(section: str) -> list[str]:
    rows = describe(section)
    if not rows:
        return ["No options.", ""]
    table = ["| option | default | allowed | meaning |", "|---|---|---|---|"]
    for option, allowed, default, doc in rows:
        cells = [f"`{option}`", f"`{yaml_value(default)}`", allowed, doc]
        table.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return table + [""]


if __name__ == "__main__":
    Path(sys.argv[1]).write_text(markdown())
