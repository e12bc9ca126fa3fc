why: 'a binary PLY cut short'
argv: [detect, '{case}/cut.ply', -o, '{out}/x.json']
exit: 1
stderr: 'cut\.ply.*truncated'
