# the sample scene's grasps JSON, then edited (detect: ~2 s)
import json, shutil, sys
from topgrasp.config import resolve
from topgrasp.io.results import scene_document
from topgrasp.pipeline import detect
shutil.copy(f"{sys.argv[2]}/seed_world.ply", "seed_world.ply")
cfg = resolve()
doc = scene_document(detect("seed_world.ply", cfg), cfg.as_dict())

# copies enough to hold more points than the config keeps (~30 copies, < 1 MB)
first = doc["objects"][0]
doc["objects"] = [first] * (doc["n_points"] // first["n_points"] + 2)
open("x.grasps.json", "w").write(json.dumps(doc))
