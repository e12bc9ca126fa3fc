"""topgrasp from Python: the same grasps document `topgrasp detect` writes, in process."""

import numpy as np

import topgrasp
from topgrasp.io.clouds import read_cloud

# A file, with the config as `--set` would change it.
doc = topgrasp.detect("data/samples/seed_world.ply", overrides={"gripper.max_opening": 0.1})
for obj in doc["objects"]:
    for grasp in obj["grasps"]:
        print(obj["id"], grasp["method"], round(grasp["width"], 4), grasp["center"])

# Points you already have: an (N, 3) array in metres, in the sensor's frame (the sensor at
# the origin), with colours if you have them.
cloud = read_cloud("data/samples/clutter.ply").cloud
doc = topgrasp.detect(cloud.points, colors=cloud.colors, config="configs/default.yaml")
print(
    doc["status"],
    len(doc["objects"]),
    "objects",
    sum(len(o["grasps"]) for o in doc["objects"]),
    "grasps",
)
pose = np.array(doc["objects"][0]["grasps"][0]["pose"])  # 4x4 gripper -> sensor
