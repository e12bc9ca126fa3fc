why: 'a YAML config giving table.distance_threshold twice (PyYAML kept the last)'
argv: [config, validate, '{case}/dup.yaml']
exit: 2
stderr: "dup\\.yaml: not valid YAML \\(found key 'distance_threshold' twice at line 4 column 3\\)"
