why: 'a YAML config whose sensor_to_robot holds itself (numpy spun until the kernel killed it)'
argv: [config, validate, '{case}/self.yaml']
exit: 2
stderr: 'self\.yaml: YAML alias \*a inside what it names'
