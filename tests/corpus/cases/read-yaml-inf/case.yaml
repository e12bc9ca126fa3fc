why: 'a YAML config with distance_threshold .inf (passed, then an internal error at write)'
argv: [config, validate, '{case}/inf.yaml']
exit: 2
stderr: "inf\\.yaml: stage 'table': 'distance_threshold' must be a float in \\(0, inf\\); got inf"
