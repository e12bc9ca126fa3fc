import os
os.mkdir("folder.ply")
