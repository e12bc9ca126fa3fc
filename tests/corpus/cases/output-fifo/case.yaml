why: '-o names a FIFO: refused before any work, never replaced by a file'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/pipe']
exit: 2
stderr: '^topgrasp: --output .*/pipe: it is a FIFO \(named pipe\), not a regular file$'
