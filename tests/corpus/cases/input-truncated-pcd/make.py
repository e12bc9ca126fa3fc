from pathlib import Path

from tests.clouds import cut, small_cloud
from topgrasp.io.clouds import write_pcd

write_pcd("cut.pcd", small_cloud())
cut(Path("cut.pcd"), 3000)
