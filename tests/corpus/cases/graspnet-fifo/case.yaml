why: 'detect --format graspnet: its array (x.graspnet.npy) is a FIFO: refused'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', --format, graspnet]
exit: 2
stderr: 'x\.graspnet\.npy: it is a FIFO'
