why: '-o is a symlink to a FIFO: what it points to counts, refused'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/link.json']
exit: 2
stderr: '--output .*/link\.json: it is a FIFO'
