why: '-c names no file'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', -c, '{case}/nope.yaml']
exit: 2
stderr: 'nope\.yaml: no such config file'
