why: 'view of a grasps JSON whose object rows say [0, 300000000] (7.3 GB before)'
argv: [view, '{case}/x.grasps.json', -o, '{out}/x.png']
exit: 1
stderr: 'seed_world\.ply: an object.s rows run to row 299999999, past the 307200 rows of the file'
