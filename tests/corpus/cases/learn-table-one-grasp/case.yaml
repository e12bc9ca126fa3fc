why: 'learn table on a set of one grasp: the same'
argv: [learn, table, '{case}/one']
exit: 1
stderr: 'one/labels\.json: 1 labelled grasp'
