import os, stat, sys
# A /dev/null of our own (as root); elsewhere a FIFO stands in for it.
try:
    os.mknod(f"{sys.argv[1]}/null", 0o666 | stat.S_IFCHR, os.makedev(1, 3))
except OSError:
    os.mkfifo(f"{sys.argv[1]}/null")
