import os

deep = "[" * 100_000 + "]" * 100_000
os.mkdir("set")
open("set/labels.json", "w").write(deep)
