why: 'view of a grasps JSON whose input.path is the 193-byte PLY of 10^8 vertices'
argv: [view, '{case}/x.grasps.json', -o, '{out}/x.png']
exit: 1
stderr: 'list\.ply: truncated binary_little_endian PLY: header declares 100000000 vertices'
