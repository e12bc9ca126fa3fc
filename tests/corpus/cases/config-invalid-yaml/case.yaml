why: 'config validate on broken YAML'
argv: [config, validate, '{case}/bad.yaml']
exit: 2
stderr: 'bad\.yaml: not valid YAML'
