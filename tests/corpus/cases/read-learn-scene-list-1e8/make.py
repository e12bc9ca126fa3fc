import json, os
os.mkdir("set")
os.chdir("set")

# A 193-byte binary PLY declaring 10^8 vertices with a list property (20 s, 2 GB before).
open("list.ply", "wb").write(
    b"ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\n"
    b"property float y\nproperty float z\nproperty list uchar int extra\nend_header\n"
    + bytes(40))

labels = {"schema": "topgrasp.grasp_labels", "version": 1, "frame": "cloud",
          "scenes": [{"cloud": "list.ply", "grasps": [{"point": [0, 0, 0], "label": [1, 0, 0]}]}]}
open("labels.json", "w").write(json.dumps(labels))
