why: 'learn train on a labels.json nested 100k deep (internal error: RecursionError before)'
argv: [learn, train, '{case}/set', -o, '{out}/m.json']
exit: 1
stderr: 'labels\.json: JSON nested more than 100 deep'
