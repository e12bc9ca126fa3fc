why: 'the scene does not exist'
argv: [detect, '{case}/missing.ply', -o, '{out}/x.json']
exit: 1
stderr: 'missing\.ply: no such file'
