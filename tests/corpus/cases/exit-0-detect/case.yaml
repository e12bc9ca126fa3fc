why: 'a scene with graspable objects: 0, the JSON and its report written'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', -q]
exit: 0
writes: [x.json, x.md]
