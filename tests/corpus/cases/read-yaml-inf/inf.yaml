table:
  distance_threshold: .inf
