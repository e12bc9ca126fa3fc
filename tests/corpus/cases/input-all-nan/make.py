import numpy as np

from topgrasp.io.clouds import write_cloud
from topgrasp.model import Cloud

write_cloud("nan.ply", Cloud(points=np.full((100, 3), np.nan), index=np.arange(100)))
