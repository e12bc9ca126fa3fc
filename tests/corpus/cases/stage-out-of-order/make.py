import numpy as np
from topgrasp.io.clouds import write_cloud
from topgrasp.model import Cloud

rng = np.random.default_rng(0)
xy = rng.uniform(-0.3, 0.3, (4000, 2))
points = np.c_[xy, 0.8 + 0.001 * rng.standard_normal(4000)]
write_cloud("plane.ply", Cloud(points=points, index=np.arange(4000)))
