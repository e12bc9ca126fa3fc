table: {distance_threshold: [
