why: 'a 313-byte YAML billion laughs under seed (a minute and 3.5 GB, MemoryError, before)'
argv: [config, validate, '{case}/laughs.yaml']
exit: 2
stderr: 'laughs\.yaml: YAML of more than 100000 values'
