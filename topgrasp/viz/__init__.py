"""Pictures of one scene, from its grasps document and its cloud (`detect --viz`, `view`).

- labels.py: which object, or the table, every point of the original file belongs to;
- geometry.py: outlines, contacts and gripper boxes in 3-D, colours, the sensor's projection;
- figure.py: the PNG (matplotlib, Agg): the sensor's view and a top-down view in the table frame;
- interactive.py: the 3-D HTML (plotly).

matplotlib and plotly are imported by the functions that draw, so importing this package (the
CLI does, to check an output's suffix) stays cheap.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from topgrasp.errors import ConfigError, InputError
from topgrasp.model import Cloud, Scene

#: the suffix of a picture file -> what it holds
PICTURE_KINDS = {
    ".png": "the sensor's view and a top-down view",
    ".html": "an interactive 3-D view",
}


def check_kind(path: str | Path, option: str) -> None:
    """ConfigError naming `option` unless `path` ends in a picture suffix (.png or .html)."""
    if Path(path).suffix.lower() not in PICTURE_KINDS:
        raise ConfigError(
            f"{option} {path}: expected a .png file (the sensor's view and a "
            f"top-down view) or an .html file (an interactive 3-D view)"
        )


def scene_cloud(
    doc: dict[str, Any], doc_path: str | Path, cloud_path: str | Path | None = None
) -> Cloud:
    """The cloud a document was made from, as `read_cloud` reads it.

    cloud_path : where it is; None: the document's input.path as given, or, when that is a
                 relative path where no file is, relative to the document's folder (a
                 result moved together with its scan)
    Raises InputError when there is no such cloud, or its sha256 differs from the document's.
    """
    from topgrasp.io.clouds import read_cloud
    from topgrasp.io.results import input_path

    path = input_path(doc, doc_path, cloud_path)
    loaded = read_cloud(path)
    if loaded.source.sha256 != doc["input"]["sha256"]:
        raise InputError(
            f"{path}: not the cloud {doc_path} was made from (sha256 "
            f"{loaded.source.sha256[:12]}..., the document's "
            f"{doc['input']['sha256'][:12]}...)"
        )
    return loaded.cloud


def write_picture(path: str | Path, doc: dict[str, Any], cloud: Cloud, scene: Scene) -> None:
    """Draw the scene of `doc` into `path`, a .png or an .html file, all or nothing.

    cloud, scene : the file the document was made from and the document's scene on the
                   points the pipeline kept of it, as pipeline.document_scene gives them
    """
    from topgrasp.io.atomic import atomic_output
    from topgrasp.viz.labels import label_cloud

    labelled = label_cloud(cloud, scene)
    with atomic_output(path) as tmp:
        if Path(path).suffix.lower() == ".png":
            from topgrasp.viz.figure import scene_figure

            # The temporary name has no .png suffix: say the format.
            scene_figure(doc, labelled).savefig(tmp, format="png")
        else:
            from topgrasp.viz.interactive import scene_figure_3d, write_html

            write_html(scene_figure_3d(doc, labelled), tmp)
