import socket, sys
socket.socket(socket.AF_UNIX).bind(f"{sys.argv[1]}/sock")
