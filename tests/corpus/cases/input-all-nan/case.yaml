why: 'a PLY whose every point is NaN'
argv: [detect, '{case}/nan.ply', -o, '{out}/x.json']
exit: 1
stderr: 'nan\.ply.*no finite points'
