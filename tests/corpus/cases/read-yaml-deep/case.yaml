why: 'a YAML config holding a 100k-deep list (internal error: RecursionError before)'
argv: [config, validate, '{case}/deep.yaml']
exit: 2
stderr: 'deep\.yaml: YAML nested more than 100 deep'
