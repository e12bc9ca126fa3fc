open("deep.yaml", "w").write("seed: " + "[" * 100_000 + "]" * 100_000 + "\n")
