"""The shipped configs ("presets"): YAML files in this package, so that they install with it
and `--preset NAME` works from any folder. The checkout's `configs/` is a link to this folder
(the README's `-c configs/seed-pcl.yaml` examples), not a copy: one source of truth.

A preset's description is the first line of its leading comment.
"""

from __future__ import annotations

from pathlib import Path

from topgrasp.errors import ConfigError

FOLDER = Path(__file__).resolve().parent


def names() -> list[str]:
    """Every preset's name, sorted (without reading the files: --help lists them)."""
    return sorted(path.stem for path in FOLDER.glob("*.yaml"))


def presets() -> dict[str, str]:
    """Name -> one-line description of every preset, sorted by name."""
    return {name: _description(FOLDER / f"{name}.yaml") for name in names()}


def preset_path(name: str) -> Path:
    """The YAML file of preset `name`; a ConfigError listing the valid names otherwise."""
    path = FOLDER / f"{name}.yaml"
    # only the names names() lists: `--preset ../x` must not reach outside the package
    if name not in names():
        raise ConfigError(
            naming=lambda n: (
                f"{n('preset')} {name!r}: no such preset; valid: "
                f"{', '.join(names())} (topgrasp config presets)"
            )
        )
    return path


def _description(path: Path) -> str:
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            return line.lstrip("#").strip().rstrip(",")
        if line.strip():
            break
    return ""
