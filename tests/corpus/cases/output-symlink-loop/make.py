import os, sys
os.symlink("b.json", f"{sys.argv[1]}/a.json")
os.symlink("a.json", f"{sys.argv[1]}/b.json")
