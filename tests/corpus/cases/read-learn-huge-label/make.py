import json, shutil, sys
shutil.copytree(f"{sys.argv[2]}/grasp_labels", "set")
doc = json.load(open("set/labels.json"))
doc["scenes"][0]["grasps"][0]["label"] = [1e308, 1e308, 0.0]
open("set/labels.json", "w").write(json.dumps(doc))
