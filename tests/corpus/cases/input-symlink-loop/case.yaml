why: 'the scene is a symlink loop: named, exit 1'
argv: [detect, '{case}/a.ply', -o, '{out}/x.json']
exit: 1
stderr: '^topgrasp: .*a\.ply: cannot read: Too many levels of symbolic links$'
