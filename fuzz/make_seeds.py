"""Write the seed corpora of the fuzz targets: a few small valid inputs each, made by
topgrasp's own writers (python fuzz/make_seeds.py; the results are committed in
fuzz/corpus/TARGET/)."""

from __future__ import annotations

import json
import shutil
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fuzz.targets import tiny_cloud  # noqa: E402
from topgrasp.config import resolve, to_yaml  # noqa: E402
from topgrasp.io.clouds import write_cloud, write_pcd  # noqa: E402
from topgrasp.io.results import scene_document  # noqa: E402
from topgrasp.io.scene_file import save_scene  # noqa: E402
from topgrasp.model import Cloud, Scene, Source  # noqa: E402
from topgrasp.pipeline import PIPELINE, Context, run_stages  # noqa: E402

CORPUS = ROOT / "fuzz" / "corpus"


def small_cloud(n: int = 6) -> Cloud:
    rng = np.random.default_rng(0)
    return Cloud(
        points=rng.normal(size=(n, 3)).round(3),
        index=np.arange(n),
        colors=rng.integers(0, 256, (n, 3), dtype=np.uint8),
        labels=np.arange(n, dtype=np.int64),
        width=n,
        height=1,
    )


def clouds(folder: Path, kind: str) -> None:
    cloud = small_cloud()
    if kind == "ply":
        write_cloud(
            folder / "binary.ply",
            cloud,
            columns={"intensity": np.arange(6) * 0.5},
            comments=["made by fuzz/make_seeds.py"],
        )
        write_cloud(
            folder / "grid.ply",
            replace(cloud.take(np.arange(4)), index=np.array([0, 2, 5, 7]), width=4, height=2),
            coordinates="float",
        )
        (folder / "ascii.ply").write_bytes(
            b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
            b"property float z\nproperty list uchar int extra\nelement face 1\n"
            b"property list uchar int vertex_indices\nend_header\n0 0 1 0\n1 1 1 2 5 6\n3 0 1 1\n"
        )
    else:
        for encoding in ("ascii", "binary", "binary_compressed"):
            write_pcd(folder / f"{encoding}.pcd", cloud, encoding=encoding)


def scenes() -> tuple[Scene, dict]:
    """The tiny cloud run up to each stage, and the config."""
    cfg = resolve(None, ["cluster.min_points=3", "top_surface.min_points=3"])
    path = CORPUS.parent / "tiny.ply"
    write_cloud(path, tiny_cloud())
    scene = Scene(source=Source(path=str(path)))
    out = []
    for name in PIPELINE:
        scene = run_stages(scene, [name], Context(cfg))
        out.append((name, scene))
    path.unlink()
    return out, cfg


def main() -> None:
    shutil.rmtree(CORPUS, ignore_errors=True)
    for kind in ("ply", "pcd", "grasps", "config", "stage"):
        (CORPUS / kind).mkdir(parents=True)
    clouds(CORPUS / "ply", "ply")
    clouds(CORPUS / "pcd", "pcd")
    staged, cfg = scenes()
    for name, scene in staged:
        if name in ("load", "table", "cluster", "quality"):
            save_scene(CORPUS / "stage" / f"{name}.ply", scene, cfg.as_dict())
    for name, scene in staged[-1:] + staged[3:4]:
        doc = scene_document(scene, cfg.as_dict())
        (CORPUS / "grasps" / f"{name}.json").write_text(json.dumps(doc, indent=1))
    (CORPUS / "config" / "default.yaml").write_text(to_yaml(resolve()))
    (CORPUS / "config" / "aliases.yaml").write_text(
        "seed: 3\ngripper: &g {max_opening: 0.08, friction: 5e-1}\n"
        "table: {<<: {iterations: 50}, distance_threshold: 1E-2}\n"
        "crop: {z_min: -2, z_max: .5}\nhull: {backend: pcl, radius: 0.01}\n"
    )
    (CORPUS / "config" / "set.txt").write_text("--set 5e-3\n")
    for path in sorted(CORPUS.rglob("*.*")):  # what to commit
        print(f"{path.relative_to(ROOT)}: {path.stat().st_size} bytes")


if __name__ == "__main__":
    main()
