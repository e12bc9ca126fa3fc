import os, sys
os.mkfifo(f"{sys.argv[1]}/x.graspnet.npy")
