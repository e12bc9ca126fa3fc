why: '--orientation-model /etc/passwd (a copy): refused before any scene'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', --orientation-model, '{case}/passwd']
exit: 2
stderr: '^topgrasp: orientation\.model: .*passwd: not valid JSON'
