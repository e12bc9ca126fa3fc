import os, sys
os.mkdir("ds")
os.symlink(f"{sys.argv[2]}/seed_world.ply", "ds/seed_world.ply")
