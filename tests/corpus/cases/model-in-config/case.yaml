why: 'orientation.model in a config file names a bad model: eval refuses before any scan'
argv: [eval, '{samples}', -c, '{case}/c.yaml', -o, '{out}/ev']
exit: 2
stderr: '^topgrasp: orientation\.model: .*/m\.json: not a topgrasp orientation model'
