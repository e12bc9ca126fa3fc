open("empty.ply", "wb").close()
