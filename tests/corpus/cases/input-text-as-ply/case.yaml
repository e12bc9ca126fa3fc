why: 'a text file named .ply'
argv: [detect, '{case}/notes.ply', -o, '{out}/x.json']
exit: 1
stderr: 'notes\.ply'
