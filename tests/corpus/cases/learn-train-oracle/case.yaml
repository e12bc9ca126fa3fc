why: 'learn train --orient oracle: it needs the labels of new grasps'
argv: [learn, train, '{samples}/grasp_labels', -o, '{out}/m.json', --orient, oracle]
exit: 2
stderr: '--orient oracle'
