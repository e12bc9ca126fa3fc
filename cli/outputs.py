"""Checks, before anything runs, that a command's outputs can be written: each problem is
a usage error (exit 2) naming the option, so that a wrong path costs no wait."""

from __future__ import annotations

import os
from pathlib import Path
from typing import List


def check_outputs(targets: List[Path], inputs: List[Path], write_cfg=None,
                  option: str = "--output") -> List[Path]:
    """A usage error, before anything runs, for an output that could not be written (its
    directory is read-only or could not be made; it is a directory, a FIFO, a device, read-only: see
    io/atomic.py's output_problem) or would replace an input or another output. With
    `write_cfg`, each target is a grasps JSON and the files written beside it count too.
    `option` is what the messages call the output. Returns every file to be written."""
    from topgrasp.errors import ConfigError
    from topgrasp.io.atomic import output_problem

    # realpath, not Path.resolve: that raises on a symlink loop, which output_problem names
    sources = {os.path.realpath(p) for p in inputs}
    written = []
    for target in targets:
        paths = [target]
        if write_cfg is not None:
            from topgrasp.stages.write import output_paths as written_by

            paths = written_by(target, write_cfg)
        if len(set(paths)) < len(paths):
            raise ConfigError(f"{option} {target}: the report (.md) or the graspnet array "
                              f"(.graspnet.npy) would replace it; give the grasps file another "
                              f"name (e.g. .json)")
        for path in paths:
            if not Path(path).parent.exists():  # made when written: can it be?
                check_folder(Path(path).parent, "it would hold the output", option)
                continue
            problem = output_problem(path)
            if problem is not None:
                raise ConfigError(f"{option} {path}: {problem}")
            if os.path.realpath(path) in sources:
                raise ConfigError(f"{option} {path}: is an input file; writing there would "
                                  f"destroy it")
        written += paths
    return written


def check_folder(folder: Path, writes: str, option: str = "--output") -> None:
    """A usage error, before anything runs, for an output folder that could not be made or
    written to (it is a file, or what would hold it is not a writable directory). `writes`
    says what the command puts there, `option` what the messages call it."""
    from topgrasp.errors import ConfigError

    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"{option} {folder}: is a file; {writes}")
    parent = next(p for p in [folder, *folder.absolute().parents] if p.exists())
    if not parent.is_dir():
        raise ConfigError(f"{option} {folder}: '{parent}' is a file, not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {folder}: '{parent}' is not writable")
