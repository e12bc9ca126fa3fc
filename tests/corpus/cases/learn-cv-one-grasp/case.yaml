why: 'learn cv on a set of one grasp: one line naming its labels.json'
argv: [learn, cv, '{case}/one']
exit: 1
stderr: 'one/labels\.json: 1 labelled grasp; cross-validation needs at least 2$'
