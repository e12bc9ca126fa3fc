tabel: {distance_threshold: 1}
