why: '-o in a folder under a file: refused before the imports (a missing folder is made)'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json/nowhere/x.json']
before: {x.json: "mine"}
exit: 2
stderr: 'x.json/nowhere: ''.*/x.json'' is a file, not a directory$'
