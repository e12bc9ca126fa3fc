open("deep.json", "w").write("[" * 100000 + "]" * 100000)
