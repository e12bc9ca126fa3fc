why: 'the disk fills up and there was no earlier result: nothing left, not even a temporary file'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', -q]
exit: 1
stderr: 'x\.json: cannot write: File too large$'
fsize: 20000
