# the sample scene's grasps JSON, then edited (detect: ~2 s)
import json, shutil, sys
from topgrasp.config import resolve
from topgrasp.io.results import scene_document
from topgrasp.pipeline import detect
shutil.copy(f"{sys.argv[2]}/seed_world.ply", "seed_world.ply")
cfg = resolve()
doc = scene_document(detect("seed_world.ply", cfg), cfg.as_dict())

doc["objects"][0]["rows"] = [0, 300_000_000]
open("x.grasps.json", "w").write(json.dumps(doc))
