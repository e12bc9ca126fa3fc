why: 'stage -o names a FIFO: refused'
argv: [stage, load, '{samples}/seed_world.ply', -o, '{out}/s.ply']
exit: 2
stderr: '--output .*/s\.ply: it is a FIFO'
