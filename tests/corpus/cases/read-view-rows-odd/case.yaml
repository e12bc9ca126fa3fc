why: 'view of a grasps JSON whose object rows have an odd number of counts'
argv: [view, '{case}/x.grasps.json', -o, '{out}/x.png']
exit: 1
stderr: 'seed_world\.ply: an object.s rows must be an even number of counts'
