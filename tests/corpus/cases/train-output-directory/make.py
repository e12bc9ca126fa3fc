import os, sys
os.mkdir(f"{sys.argv[1]}/model")
