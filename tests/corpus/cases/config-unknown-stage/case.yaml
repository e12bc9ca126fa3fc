why: 'a config with an unknown stage'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', -c, '{case}/bad.yaml']
exit: 2
stderr: 'bad\.yaml: unknown stage ''tabel'''
