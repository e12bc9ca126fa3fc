why: '-o in a folder that does not exist: refused before the imports'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/nowhere/x.json']
exit: 2
stderr: 'directory ''.*/nowhere'' does not exist$'
