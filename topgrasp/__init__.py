"""topgrasp: two-finger grasps on the top surfaces of objects standing on a table.

`topgrasp.detect(path_or_points, config=None, overrides=None)` runs the pipeline in process
and returns the grasps document (`topgrasp.api`).
"""

__version__ = "0.1.0"
__all__ = ["__version__", "detect"]


def __getattr__(name):
    # Imported on first use: `import topgrasp` (for __version__, or by the CLI, whose --help
    # must stay fast) does not pay for numpy, scipy and every stage.
    if name == "detect":
        from topgrasp.api import detect

        return detect
    raise AttributeError(f"module 'topgrasp' has no attribute {name!r}")
