why: 'learn train on one grasp: a model (nothing to cross-validate)'
argv: [learn, train, '{case}/one', -o, '{out}/m.json']
exit: 0
writes: [m.json]
