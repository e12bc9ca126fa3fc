table: {dist: 1}
