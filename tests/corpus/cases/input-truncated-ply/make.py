import numpy as np
from topgrasp.io.clouds import write_cloud, write_pcd
from topgrasp.model import Cloud

cloud = Cloud(points=np.random.default_rng(0).random((1000, 3)), index=np.arange(1000))
write_cloud("cut.ply", cloud)
data = open("cut.ply", "rb").read()
open("cut.ply", "wb").write(data[:-5000])
