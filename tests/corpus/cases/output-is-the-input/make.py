from tests.clouds import plane_cloud
from topgrasp.io.clouds import write_cloud

write_cloud("plane.ply", plane_cloud(4000))  # a bare table: every stage runs, no grasp
