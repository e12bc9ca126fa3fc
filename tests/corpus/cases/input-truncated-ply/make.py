from pathlib import Path

from tests.clouds import cut, small_cloud
from topgrasp.io.clouds import write_cloud

write_cloud("cut.ply", small_cloud())
cut(Path("cut.ply"), 5000)
