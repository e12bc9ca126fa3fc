seed: 1
table:
  distance_threshold: 0.01
  distance_threshold: 0.02
