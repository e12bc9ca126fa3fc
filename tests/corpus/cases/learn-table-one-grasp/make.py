import json, os, sys

# The shipped set cut to its first grasp; the scene's cloud as shipped (linked, not copied).
doc = json.load(open(f"{sys.argv[2]}/grasp_labels/labels.json"))
doc["scenes"] = [{**doc["scenes"][0], "grasps": doc["scenes"][0]["grasps"][:1]}]
os.mkdir("one")
json.dump(doc, open("one/labels.json", "w"), indent=1)
cloud = doc["scenes"][0]["cloud"]
os.symlink(f"{sys.argv[2]}/grasp_labels/{cloud}", f"one/{cloud}")
