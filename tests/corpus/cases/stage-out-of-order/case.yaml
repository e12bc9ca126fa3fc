why: 'stage hull on a raw scan: it needs earlier stages'
argv: [stage, hull, '{case}/plane.ply', -o, '{out}/s.ply']
exit: 1
stderr: 'stage ''hull'': needs'
