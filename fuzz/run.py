"""Coverage-guided fuzzing of one reader with atheris (libFuzzer):

    python fuzz/run.py TARGET [libFuzzer options] [CORPUS_DIR ...]

TARGET is one of fuzz/targets.py's (ply, pcd, grasps, config, stage). An input that makes
the reader raise anything but a TopgraspError, exceed -rss_limit_mb or run past -timeout
is a crash, written where -artifact_prefix says; `make fuzz` runs every target.
"""

from __future__ import annotations

import sys
from pathlib import Path

import atheris

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

with atheris.instrument_imports(include=["topgrasp", "plyfile", "pypcd4", "yaml", "fuzz"]):
    # the readers import these lazily; imported here, under instrumentation, for coverage
    import plyfile  # noqa: F401
    import pypcd4  # noqa: F401
    import yaml  # noqa: F401

    import topgrasp.config  # noqa: F401
    import topgrasp.io.clouds  # noqa: F401
    import topgrasp.io.results  # noqa: F401
    import topgrasp.io.scene_file  # noqa: F401
    import topgrasp.viz.labels  # noqa: F401
    from fuzz import targets


def main() -> None:
    name = sys.argv.pop(1) if len(sys.argv) > 1 else ""
    if name not in targets.TARGETS:
        sys.exit(f"usage: {sys.argv[0]} {{{','.join(targets.TARGETS)}}} [libFuzzer options]")
    target = targets.TARGETS[name]
    targets.tiny_cloud()  # built once, before the fuzzing starts
    import warnings

    warnings.simplefilter("error")  # a warning on the way is a crash too (issue 10)

    def one(data: bytes) -> None:
        try:
            target(data)
        except targets.EXPECTED:
            pass

    atheris.Setup(sys.argv, one)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
