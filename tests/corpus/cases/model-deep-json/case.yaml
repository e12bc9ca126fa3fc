why: '--orientation-model is 100k-deep JSON: refused before any scene'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', --orientation-model, '{case}/deep.json']
exit: 2
stderr: 'deep\.json'
