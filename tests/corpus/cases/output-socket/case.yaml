why: '-o names a Unix socket: refused, never replaced'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/sock']
exit: 2
stderr: '--output .*/sock: it is a socket, not a regular file$'
