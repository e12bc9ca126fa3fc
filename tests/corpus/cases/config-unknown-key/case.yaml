why: 'a config with an unknown option'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', -c, '{case}/bad.yaml']
exit: 2
stderr: 'bad\.yaml: stage ''table'': unknown option ''dist'''
