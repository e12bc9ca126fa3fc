import numpy as np
from topgrasp.io.clouds import write_cloud
from topgrasp.model import Cloud
rng = np.random.default_rng(0)
points = np.c_[rng.uniform(-0.3, 0.3, (2000, 2)), np.full(2000, 0.8)]
points[5] = [1e30, 0.1, 1.0]
write_cloud("far.ply", Cloud(points=points, index=np.arange(2000)))
