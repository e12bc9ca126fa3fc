why: '--orientation-model is JSON but not a model: refused'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', --orientation-model, '{case}/m.json']
exit: 2
stderr: 'm\.json: not a topgrasp orientation model'
