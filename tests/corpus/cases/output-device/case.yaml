why: '-o names a character device (as /dev/null, made here): refused, never replaced'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/null']
exit: 2
stderr: '^topgrasp: --output .*/null: it is a (character device|FIFO \(named pipe\)), not a regular file$'
