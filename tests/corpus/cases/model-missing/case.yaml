why: '--orientation-model names no file: refused before any scene'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', --orientation-model, '{case}/none.json']
exit: 2
stderr: 'orientation\.model: .*none\.json: no such model file$'
