why: 'the scene is a directory'
argv: [detect, '{case}/folder.ply', -o, '{out}/x.json']
exit: 1
stderr: 'folder\.ply.*directory'
