why: 'the scene is an empty file'
argv: [detect, '{case}/empty.ply', -o, '{out}/x.json']
exit: 1
stderr: 'empty\.ply.*empty'
