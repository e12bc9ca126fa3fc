why: 'the report beside the grasps JSON (x.md) is a FIFO: refused before any work'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json']
exit: 2
stderr: '--output .*/x\.md: it is a FIFO'
