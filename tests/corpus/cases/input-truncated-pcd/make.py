import numpy as np
from topgrasp.io.clouds import write_cloud, write_pcd
from topgrasp.model import Cloud

cloud = Cloud(points=np.random.default_rng(0).random((1000, 3)), index=np.arange(1000))
write_pcd("cut.pcd", cloud)
data = open("cut.pcd", "rb").read()
open("cut.pcd", "wb").write(data[:-3000])
