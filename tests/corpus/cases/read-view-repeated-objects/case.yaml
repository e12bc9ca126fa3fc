why: 'view of a grasps JSON repeating an object until its copies hold more points than the cloud keeps'
argv: [view, '{case}/x.grasps.json', -o, '{out}/x.png']
exit: 1
stderr: 'seed_world\.ply: the document.s objects hold \d+ points, more than the \d+ its config keeps'
