deep = "[" * 100_000 + "]" * 100_000
open("deep.json", "w").write(deep)
