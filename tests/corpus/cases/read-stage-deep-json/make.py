# the stage file `stage table` writes for a small synthetic table scene, header edited
import json
import numpy as np
from topgrasp.config import resolve
from topgrasp.io.clouds import write_cloud
from topgrasp.io.scene_file import save_scene
from topgrasp.model import Cloud, Scene, Source
from topgrasp.pipeline import Context, run_stages
rng = np.random.default_rng(0)
xy = rng.uniform(-0.3, 0.3, (4000, 2))
write_cloud("plane.ply", Cloud(points=np.c_[xy, 0.8 + 0.001 * rng.standard_normal(4000)],
                               index=np.arange(4000)))
cfg = resolve()
scene = run_stages(Scene(source=Source(path="plane.ply")),
                   ["load", "crop", "denoise", "downsample", "table"], Context(cfg))
save_scene("table.ply", scene, cfg.as_dict())
data = open("table.ply", "rb").read()
head, body = data.split(b"end_header\n", 1)
marker = b"comment topgrasp-scene "
before, rest = head.split(marker, 1)
text, after = rest.split(b"\n", 1) if b"\n" in rest else (rest, b"")

def write(edited: str) -> None:
    open("table.ply", "wb").write(before + marker + edited.encode() + b"\n" + after
                                  + b"end_header\n" + body)

write("[" * 100_000 + "]" * 100_000)
