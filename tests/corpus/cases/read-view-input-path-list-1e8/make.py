# A 193-byte binary PLY declaring 10^8 vertices with a list property (20 s, 2 GB before).
open("list.ply", "wb").write(
    b"ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\n"
    b"property float y\nproperty float z\nproperty list uchar int extra\nend_header\n"
    + bytes(40))

import hashlib, json
sha = hashlib.sha256(open("list.ply", "rb").read()).hexdigest()
doc = {"schema": "topgrasp.grasps", "version": 1, "generator": "topgrasp 0.1.0",
       "frame": "input", "units": "metres",
       "input": {"path": "list.ply", "sha256": sha, "format": "ply binary_little_endian",
                 "n_points": 100000000, "width": 100000000, "height": 1,
                 "fields": ["x", "y", "z", "extra"]},
       "config": {"seed": 0}, "status": "ok", "n_points": 0, "table": None,
       "timings": [], "total_seconds": 0, "objects": []}
open("x.grasps.json", "w").write(json.dumps(doc))
