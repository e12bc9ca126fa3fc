import os
os.symlink("b.ply", "a.ply")
os.symlink("a.ply", "b.ply")
