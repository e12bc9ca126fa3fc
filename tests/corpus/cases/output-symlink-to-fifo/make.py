import os, sys
os.mkfifo(f"{sys.argv[1]}/pipe")
os.symlink("pipe", f"{sys.argv[1]}/link.json")
