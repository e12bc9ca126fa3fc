why: 'a bare table: every stage runs, no grasp (3), the JSON says why'
argv: [detect, '{case}/plane.ply', -o, '{out}/x.json', -q]
exit: 3
writes: [x.json, x.md]
