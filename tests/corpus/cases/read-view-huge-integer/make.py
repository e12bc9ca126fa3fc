open("big.json", "w").write("[" + "7" * 5000 + "]")
